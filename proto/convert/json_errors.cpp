#include "proto/convert/json_errors.h"

namespace weft::convert {

std::string OneLine(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

std::string JsonError(const std::string& prefix, const std::string& message) {
  const std::string kUnknown = ": Cannot find field.";
  if (message.size() > kUnknown.size() &&
      message.compare(message.size() - kUnknown.size(), kUnknown.size(), kUnknown) == 0) {
    std::string path = prefix, rest = message.substr(0, message.size() - kUnknown.size());
    if (!rest.empty() && rest[0] == '(') {
      const size_t close = rest.find(") ");
      if (close != std::string::npos) {
        path += "." + rest.substr(1, close - 1);
        rest = rest.substr(close + 2);
      }
    }
    return path + "." + rest + ": unknown field";
  }
  return prefix + ": " + message;
}

}  // namespace weft::convert
