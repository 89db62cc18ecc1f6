// Turning Protobuf's JSON parse errors into weft's one-line, JSON-path-first messages.
// Shared by every *_convert.cpp.
#pragma once

#include <string>

namespace weft::convert {

// Newlines folded into spaces: every error is one line.
std::string OneLine(std::string s);

// Protobuf 3.21 reports an unknown field as "(warp) radiu: Cannot find field."; this says it as
// "<prefix>.warp.radiu: unknown field", so every error starts with a JSON path. Other messages
// become "<prefix>: <message>".
std::string JsonError(const std::string& prefix, const std::string& message);

}  // namespace weft::convert
