// weftd: the Weft gRPC server (docs/server.md). Serves weft.v1.Weft, the standard health service
// and server reflection. SIGTERM/SIGINT: stop taking jobs, requeue running tasks, exit in seconds.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include "server/service/job_manager.h"
#include "server/service/weft_service.h"
#include "server/weftd/options.h"

int main(int argc, char** argv) {
  using namespace weft::server;
  std::vector<std::string> args(argv + 1, argv + argc);
  auto opt_or = ParseWeftdOptions(args);
  if (!opt_or.ok()) {
    if (opt_or.status().code() == weft::StatusCode::kOutOfRange) {
      std::cout << opt_or.status().message();
      return 0;
    }
    std::cerr << "weftd: " << opt_or.status().message() << "\n";
    return 2;
  }
  const WeftdOptions opt = *opt_or;
  spdlog::set_level(spdlog::level::from_str(opt.log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  // Signals are taken by one thread with sigwait; block them everywhere else (before any thread).
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

  ManagerOptions mo;
  mo.data_dir = opt.data_dir;
  mo.workers = opt.workers;
  mo.cache_max_bytes = opt.cache_max_bytes;
  mo.max_photons_per_job = opt.max_photons_per_job;
  mo.max_queued_jobs = opt.max_queued_jobs;
  mo.runner.photons_per_task = opt.photons_per_task;
  mo.checkpoint_interval_s = static_cast<double>(opt.checkpoint_ms) / 1000.0;
  mo.worker_name = "weftd-" + std::to_string(::getpid());
  auto manager_or = JobManager::Open(mo);
  if (!manager_or.ok()) {
    std::cerr << "weftd: --data-dir " << opt.data_dir << ": " << manager_or.status().ToString() << "\n";
    return 1;
  }
  std::unique_ptr<JobManager> manager = std::move(manager_or).value();
  WeftServiceImpl service(manager.get());

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(opt.listen, grpc::InsecureServerCredentials(), &port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(std::min<int64_t>(opt.max_request_bytes, INT32_MAX)));
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    std::cerr << "weftd: --listen " << opt.listen << ": cannot bind\n";
    return 1;
  }
  const std::string host = opt.listen.substr(0, opt.listen.rfind(':'));
  if (!opt.port_file.empty()) {
    const std::string tmp = opt.port_file + ".tmp";
    { std::ofstream(tmp) << port << "\n"; }
    std::rename(tmp.c_str(), opt.port_file.c_str());
  }
  std::printf("listening on %s:%d\n", host.c_str(), port);
  std::fflush(stdout);
  spdlog::info("weftd listening on {}:{} data-dir={} workers={} photons-per-task={}", host, port, opt.data_dir,
               manager->workers(), opt.photons_per_task);

  std::thread waiter([&] {
    int sig = 0;
    sigwait(&sigs, &sig);
    spdlog::info("signal {}: shutting down", sig);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    (void)manager->Stop(deadline);
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  });
  server->Wait();
  waiter.join();
  manager.reset();
  spdlog::info("weftd exited cleanly");
  return 0;
}
