#include "core/io/json_text.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace weft::json_text {
namespace {

// A cursor over the text being parsed.
struct Reader {
  const std::string& s;
  size_t i = 0;

  void SkipWs() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  }
  bool Eat(char c) {
    SkipWs();
    if (i < s.size() && s[i] == c) {
      ++i;
      return true;
    }
    return false;
  }
  bool AtEnd() {
    SkipWs();
    return i == s.size();
  }
  // The span of a JSON number token, checked against the JSON grammar.
  bool NumberToken(std::string* tok) {
    SkipWs();
    const size_t b = i;
    if (i < s.size() && s[i] == '-') ++i;
    if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
    if (s[i] == '0') {
      ++i;
    } else {
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    }
    if (i < s.size() && s[i] == '.') {
      ++i;
      if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    }
    if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
      ++i;
      if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
      if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    }
    *tok = s.substr(b, i - b);
    return true;
  }
  bool Double(double* v) {
    std::string tok;
    if (!NumberToken(&tok)) return false;
    errno = 0;
    char* end = nullptr;
    *v = std::strtod(tok.c_str(), &end);
    return end == tok.c_str() + tok.size() && std::isfinite(*v);
  }
  bool Uint(uint64_t* v) {
    std::string tok;
    if (!NumberToken(&tok)) return false;
    for (char c : tok) {
      if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    }
    errno = 0;
    char* end = nullptr;
    *v = std::strtoull(tok.c_str(), &end, 10);
    return errno == 0 && end == tok.c_str() + tok.size();
  }
  static void AppendUtf8(uint32_t cp, std::string* out) {
    if (cp < 0x80) {
      out->push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }
  bool String(std::string* out) {
    if (!Eat('"')) return false;
    out->clear();
    while (i < s.size()) {
      const char c = s[i++];
      if (c == '"') return true;
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c != '\\') {
        out->push_back(c);
        continue;
      }
      if (i >= s.size()) return false;
      const char e = s[i++];
      switch (e) {
        case '"': out->push_back('"'); break;
        case '\\': out->push_back('\\'); break;
        case '/': out->push_back('/'); break;
        case 'b': out->push_back('\b'); break;
        case 'f': out->push_back('\f'); break;
        case 'n': out->push_back('\n'); break;
        case 'r': out->push_back('\r'); break;
        case 't': out->push_back('\t'); break;
        case 'u': {
          if (i + 4 > s.size()) return false;
          uint32_t cp = 0;
          for (int k = 0; k < 4; ++k) {
            const char h = s[i++];
            cp <<= 4;
            if (h >= '0' && h <= '9') cp |= h - '0';
            else if (h >= 'a' && h <= 'f') cp |= h - 'a' + 10;
            else if (h >= 'A' && h <= 'F') cp |= h - 'A' + 10;
            else return false;
          }
          if (cp >= 0xD800 && cp < 0xE000) return false;  // surrogates: not produced by Quote
          AppendUtf8(cp, out);
          break;
        }
        default: return false;
      }
    }
    return false;
  }
};

template <typename T, typename F>
bool ParseArray(const std::string& text, std::vector<T>* out, F element) {
  Reader r{text};
  out->clear();
  if (!r.Eat('[')) return false;
  if (!r.Eat(']')) {
    do {
      T v;
      if (!element(r, &v)) return false;
      out->push_back(std::move(v));
    } while (r.Eat(','));
    if (!r.Eat(']')) return false;
  }
  return r.AtEnd();
}

template <typename T, typename F>
std::string JoinArray(const std::vector<T>& v, F fmt) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) {
    if (i) s += ", ";
    s += fmt(v[i]);
  }
  return s + "]";
}

}  // namespace

std::string Number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string Quote(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"') o += "\\\"";
    else if (c == '\\') o += "\\\\";
    else if (c == '\n') o += "\\n";
    else if (c == '\t') o += "\\t";
    else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else {
      o.push_back(static_cast<char>(c));
    }
  }
  return o + "\"";
}

std::string DoubleArray(const std::vector<double>& v) { return JoinArray(v, Number); }
std::string UintArray(const std::vector<uint64_t>& v) {
  return JoinArray(v, [](uint64_t x) { return std::to_string(x); });
}
std::string StringArray(const std::vector<std::string>& v) { return JoinArray(v, Quote); }

std::string NumberObject(const std::map<std::string, double>& m) {
  std::string s = "{";
  bool first = true;
  for (const auto& [k, v] : m) {
    if (!first) s += ", ";
    first = false;
    s += Quote(k) + ": " + Number(v);
  }
  return s + "}";
}

bool ParseDoubleArray(const std::string& text, std::vector<double>* out) {
  return ParseArray(text, out, [](Reader& r, double* v) { return r.Double(v); });
}
bool ParseUintArray(const std::string& text, std::vector<uint64_t>* out) {
  return ParseArray(text, out, [](Reader& r, uint64_t* v) { return r.Uint(v); });
}
bool ParseStringArray(const std::string& text, std::vector<std::string>* out) {
  return ParseArray(text, out, [](Reader& r, std::string* v) { return r.String(v); });
}

bool ParseNumberObject(const std::string& text, std::map<std::string, double>* out) {
  Reader r{text};
  out->clear();
  if (!r.Eat('{')) return false;
  if (!r.Eat('}')) {
    do {
      std::string k;
      double v;
      if (!r.String(&k) || !r.Eat(':') || !r.Double(&v)) return false;
      if (!out->emplace(std::move(k), v).second) return false;  // duplicate key
    } while (r.Eat(','));
    if (!r.Eat('}')) return false;
  }
  return r.AtEnd();
}

}  // namespace weft::json_text
