#include "client/cli/command.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <iostream>
#include <thread>

namespace weft::cli {
namespace {

std::map<std::string, Command>& Registry() {
  static std::map<std::string, Command> registry;
  return registry;
}

void PrintCommandHelp(const Command& c) {
  std::cout << "usage: " << c.usage << "\n\n" << c.summary << "\n";
  if (!c.flags.empty()) std::cout << "\nflags:\n";
  for (const auto& f : c.flags) {
    std::string left = "  --" + f.name + (f.takes_value ? " VALUE" : "");
    if (left.size() < 26) left.resize(26, ' ');
    std::cout << left << " " << f.help;
    if (!f.default_value.empty()) std::cout << " (default " << f.default_value << ")";
    std::cout << "\n";
  }
}

void PrintTopHelp() {
  std::cout << "weft: physically based BRDFs of threads and fabrics\n\nusage: weft COMMAND [flags]\n\ncommands:\n";
  for (const auto& [name, c] : Registry()) {
    std::string left = "  " + name;
    if (left.size() < 14) left.resize(14, ' ');
    std::cout << left << " " << c.summary << "\n";
  }
  std::cout << "\n`weft COMMAND --help` describes a command. Exit codes: 0 done, 1 failed, 2 bad input,\n"
               "3 cancelled, 4 server unreachable, 5 I/O error.\n";
}

}  // namespace

bool RegisterCommand(Command command) {
  std::string name = command.name;
  Registry().emplace(name, std::move(command));
  return true;
}

int BadInput(const std::string& command, const std::string& message) {
  std::cerr << "weft " << command << ": " << message << "\n";
  return kExitBadInput;
}

bool ThreadsFlag(const Args& args, const std::string& command, int* threads, int* exit_code) {
  *threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (!args.Has("threads")) return true;
  const auto t = args.GetInt("threads");
  if (!t) {
    *exit_code = kExitBadInput;
    return false;
  }
  if (*t < 1 || *t > 256) {
    *exit_code = BadInput(command, "--threads: must be in [1, 256], got " + args.Get("threads"));
    return false;
  }
  *threads = static_cast<int>(*t);
  return true;
}

std::string Args::Get(const std::string& name) const {
  if (auto it = values_.find(name); it != values_.end()) return it->second;
  if (auto it = defaults_.find(name); it != defaults_.end()) return it->second;
  return "";
}

std::optional<double> Args::GetDouble(const std::string& name) const {
  const std::string s = Get(name);
  if (s.empty()) {
    BadInput(command_, "--" + name + ": a number is required");
    return std::nullopt;
  }
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE) {
    BadInput(command_, "--" + name + ": '" + s + "' is not a number");
    return std::nullopt;
  }
  if (std::isnan(v)) {
    BadInput(command_, "--" + name + ": NaN is not allowed");
    return std::nullopt;
  }
  return v;
}

std::optional<long long> Args::GetInt(const std::string& name) const {
  const std::string s = Get(name);
  char* end = nullptr;
  errno = 0;
  long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end == s.c_str() || *end != '\0' || errno == ERANGE) {
    // Accept integral values written as floats, e.g. 1e6.
    char* end2 = nullptr;
    double d = std::strtod(s.c_str(), &end2);
    if (!s.empty() && *end2 == '\0' && std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9e18) {
      return static_cast<long long>(d);
    }
    BadInput(command_, "--" + name + ": '" + s + "' is not a whole number");
    return std::nullopt;
  }
  return v;
}

int Dispatch(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintTopHelp();
    return argc < 2 ? kExitBadInput : kExitOk;
  }
  std::string name = argv[1];
  int first_arg = 2;
  // Two-word commands ("fabric geometry") take precedence over a one-word command of the first word.
  if (argc >= 3) {
    const std::string two = name + " " + argv[2];
    if (Registry().count(two)) name = two, first_arg = 3;
  }
  auto it = Registry().find(name);
  if (it == Registry().end()) {
    std::cerr << "weft: unknown command '" << name << "' (see `weft --help`)\n";
    return kExitBadInput;
  }
  const Command& c = it->second;
  Args args;
  args.command_ = name;
  for (const auto& f : c.flags) {
    if (!f.default_value.empty()) args.defaults_[f.name] = f.default_value;
  }
  for (int i = first_arg; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      PrintCommandHelp(c);
      return kExitOk;
    }
    if (a.rfind("--", 0) != 0 || a == "--") {
      args.positional.push_back(a);
      continue;
    }
    std::string key = a.substr(2), value;
    bool has_inline = false;
    if (auto eq = key.find('='); eq != std::string::npos) {
      value = key.substr(eq + 1);
      key = key.substr(0, eq);
      has_inline = true;
    }
    const FlagSpec* spec = nullptr;
    for (const auto& f : c.flags) {
      if (f.name == key) spec = &f;
    }
    if (!spec) return BadInput(name, "unknown flag --" + key + " (see `weft " + name + " --help`)");
    if (spec->takes_value && !has_inline) {
      if (i + 1 >= argc) return BadInput(name, "--" + key + " needs a value");
      value = argv[++i];
    } else if (!spec->takes_value) {
      if (has_inline) return BadInput(name, "--" + key + " takes no value");
      value = "true";
    }
    args.values_[key] = value;
  }
  return c.run(args);
}

}  // namespace weft::cli
