// A minimal JSON writer for the command line's summaries (objects, arrays, numbers, strings).
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace siftservo::app {

class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out) : out_(out) {}
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(const std::string& name);
  JsonWriter& value(double v);  ///< non-finite numbers are written as null
  JsonWriter& value(int v);
  JsonWriter& value(bool v);
  JsonWriter& value(const std::string& v);
  JsonWriter& null();
  /// The text, or null when it is empty (e.g. a failure reason that did not happen).
  JsonWriter& text_or_null(const std::string& v) { return v.empty() ? null() : value(v); }

 private:
  void separate();
  std::ostream& out_;
  std::vector<bool> first_;  ///< per open container: no element written yet
  bool after_key_ = false;
};

std::string json_escape(const std::string& s);

}  // namespace siftservo::app
