// Shared pieces of the remote commands (submit, watch, get, ls, cancel, cache stats): the
// --server/--json/--retry-s flags, the client, one-line errors with exit codes, job printing and
// Ctrl-C detach.
//
// Server address: --server HOST:PORT, else $WEFT_SERVER, else 127.0.0.1:50051.
// Exit codes (command.h, docs/cli.md): a job's terminal state gives 0 (SUCCEEDED), 1 (FAILED),
// 3 (CANCELLED); call errors give 2 (INVALID_ARGUMENT, NOT_FOUND, ALREADY_EXISTS,
// RESOURCE_EXHAUSTED: the request is wrong), 4 (UNAVAILABLE or DEADLINE_EXCEEDED: the server could
// not be reached in time), 5 (DATA_LOSS or a local file error), 1 otherwise; 130 when Ctrl-C
// detached from a job (the job keeps running).
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "client/cli/command.h"
#include "client/lib/client.h"

namespace weft::cli {

inline constexpr int kExitInterrupted = 130;  // 128 + SIGINT: detached, the job keeps running
inline constexpr char kDefaultServer[] = "127.0.0.1:50051";

// --server, --json, --retry-s (appended to a command's own flags).
std::vector<FlagSpec> RemoteFlags(std::vector<FlagSpec> own);
std::string ServerAddress(const Args& args);
// The client for `args` (nullptr after printing a bad --retry-s).
std::unique_ptr<Client> MakeClient(const std::string& command, const Args& args);

// "jobs/<id>" from "jobs/<id>" or a bare id.
std::string JobName(const std::string& arg);

// Prints one line "weft CMD: <what went wrong>; <what to do>" and returns the exit code.
int ReportError(const std::string& command, const Status& status, const std::string& address);
// 0 SUCCEEDED, 1 FAILED, 3 CANCELLED, 1 for a non-terminal job.
int ExitForJob(const v1::Job& job);
bool IsTerminal(const v1::Job& job);

// Protobuf JSON (snake_case field names, as the spec files use) of any message, one document.
std::string ToJson(const google::protobuf::Message& message);
// "succeeded", "running", ...
std::string StateName(v1::Job::State state);
// One human line: "jobs/ab12 succeeded: 262144 photons, error 2.31 %, from the cache".
std::string JobSummaryLine(const v1::Job& job);

// SIGINT handling for --follow / watch: Install sets the flag on Ctrl-C instead of killing the
// process (a second Ctrl-C restores the default action and kills it); Remove restores the default.
const std::atomic<bool>* InstallInterruptFlag();
void RemoveInterruptFlag();

}  // namespace weft::cli
