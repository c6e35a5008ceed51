#include "json_writer.hpp"

#include <cmath>
#include <cstdio>

namespace siftservo::app {

std::string json_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '"': r += "\\\""; break;
      case '\\': r += "\\\\"; break;
      case '\n': r += "\\n"; break;
      case '\t': r += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          r += buf;
        } else {
          r += c;
        }
    }
  }
  return r;
}

void JsonWriter::separate() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!first_.empty()) {
    if (!first_.back()) out_ << ", ";
    first_.back() = false;
  }
}

JsonWriter& JsonWriter::begin_object() { separate(); out_ << '{'; first_.push_back(true); return *this; }
JsonWriter& JsonWriter::end_object() { out_ << '}'; first_.pop_back(); return *this; }
JsonWriter& JsonWriter::begin_array() { separate(); out_ << '['; first_.push_back(true); return *this; }
JsonWriter& JsonWriter::end_array() { out_ << ']'; first_.pop_back(); return *this; }
JsonWriter& JsonWriter::key(const std::string& name) {
  separate();
  out_ << '"' << json_escape(name) << "\": ";
  after_key_ = true;
  return *this;
}
JsonWriter& JsonWriter::value(double v) {
  separate();
  if (!std::isfinite(v)) {
    out_ << "null";
  } else {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    out_ << buf;
  }
  return *this;
}
JsonWriter& JsonWriter::value(int v) { separate(); out_ << v; return *this; }
JsonWriter& JsonWriter::value(bool v) { separate(); out_ << (v ? "true" : "false"); return *this; }
JsonWriter& JsonWriter::value(const std::string& v) { separate(); out_ << '"' << json_escape(v) << '"'; return *this; }
JsonWriter& JsonWriter::null() { separate(); out_ << "null"; return *this; }

}  // namespace siftservo::app
