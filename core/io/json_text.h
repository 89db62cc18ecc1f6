// Minimal JSON text for the flat values stored in file attributes: arrays of numbers or strings and
// objects of string -> number. Doubles are written with 17 significant digits, so parse(write(x))
// returns the same bits for every finite double. Not a general JSON library: nested values are
// rejected by the parsers. Thread safety: pure functions.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace weft::json_text {

std::string Number(double v);  // "%.17g"; REQUIRES: finite
std::string Quote(const std::string& s);  // a JSON string literal with escapes
std::string DoubleArray(const std::vector<double>& v);
std::string UintArray(const std::vector<uint64_t>& v);
std::string StringArray(const std::vector<std::string>& v);
std::string NumberObject(const std::map<std::string, double>& m);

// Each returns false (leaving *out unspecified) unless `text` is exactly one value of that shape,
// with optional whitespace around tokens.
bool ParseDoubleArray(const std::string& text, std::vector<double>* out);
bool ParseUintArray(const std::string& text, std::vector<uint64_t>* out);
bool ParseStringArray(const std::string& text, std::vector<std::string>* out);
bool ParseNumberObject(const std::string& text, std::map<std::string, double>* out);

}  // namespace weft::json_text
