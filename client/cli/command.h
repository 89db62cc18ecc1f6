// The CLI's subcommand registry and flag parser. A command is one file cmd_<name>.cpp that defines
// its flags and a Run function and registers itself with WEFT_CLI_COMMAND.
//
// Exit codes (docs/cli.md): 0 done, 1 the work failed, 2 bad input (flag or spec),
// 3 the job was cancelled, 4 the server is unreachable, 5 an I/O error writing results.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace weft::cli {

enum ExitCode { kExitOk = 0, kExitFailed = 1, kExitBadInput = 2, kExitCancelled = 3,
                kExitUnreachable = 4, kExitIo = 5 };

struct FlagSpec {
  std::string name;       // without the leading "--"
  bool takes_value;       // false: a boolean switch
  std::string help;
  std::string default_value;  // shown in --help; empty: none
};

class Args {
 public:
  std::vector<std::string> positional;
  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  // The flag's value, or the spec's default, or "".
  std::string Get(const std::string& name) const;
  // Parse helpers: on a malformed value they print "weft CMD: --name: why" and return nullopt.
  std::optional<double> GetDouble(const std::string& name) const;
  std::optional<long long> GetInt(const std::string& name) const;

 private:
  friend int Dispatch(int argc, char** argv);
  std::string command_;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::string> defaults_;
};

struct Command {
  std::string name;
  std::string summary;  // one line for `weft --help`
  std::string usage;    // e.g. "weft mie --m N+Ki --x X [--angles A:B:STEP] [--json]"
  std::vector<FlagSpec> flags;
  std::function<int(const Args&)> run;
};

// Registers at static-initialisation time; returns a dummy for the macro.
bool RegisterCommand(Command command);
int Dispatch(int argc, char** argv);

// Prints "weft <command>: <message>" to stderr and returns kExitBadInput.
int BadInput(const std::string& command, const std::string& message);

// The `--threads N` flag: N in [1, 256], default the machine's hardware threads. On a bad value
// prints the error (as BadInput) and returns false with *exit_code set.
bool ThreadsFlag(const Args& args, const std::string& command, int* threads, int* exit_code);

}  // namespace weft::cli

#define WEFT_CLI_CONCAT_(a, b) a##b
#define WEFT_CLI_CONCAT(a, b) WEFT_CLI_CONCAT_(a, b)
#define WEFT_CLI_COMMAND(make_command) \
  static const bool WEFT_CLI_CONCAT(weft_cli_registered_, __LINE__) = ::weft::cli::RegisterCommand(make_command())
