#pragma once
// A reader of the Prometheus text exposition format, written from its grammar for the tests (not
// from armlab::web::MetricsText, whose output it checks): families, types, labels, escapes, values.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace armlab::testing {

struct Parsed {
  std::map<std::string, std::string> types;  // family -> counter | gauge | ...
  std::map<std::string, double> samples;     // name{labels as written} -> value
  std::vector<std::string> errors;
};

// Lines: "# HELP name text", "# TYPE name type", or "name[{l="v",...}] value". A sample's family
// must have had its TYPE line first, once; label values may hold \\, \" and \n escapes only.
inline Parsed parse_exposition(const std::string& text) {
  Parsed p;
  static const std::regex name_re("[a-zA-Z_:][a-zA-Z0-9_:]*");
  static const std::regex label_re(R"(([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\\n]|\\[\\"n])*)\")");
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string where = "line " + std::to_string(n) + ": ";
    const auto note = [&](const std::string& what) { p.errors.push_back(where + what); };
    if (line.rfind("# TYPE ", 0) == 0) {
      std::istringstream l(line.substr(7));
      std::string name, type;
      l >> name >> type;
      if (!std::regex_match(name, name_re)) note("bad name " + name);
      if (p.types.count(name)) note("second TYPE for " + name);
      if (type != "counter" && type != "gauge" && type != "histogram" && type != "summary" &&
          type != "untyped")
        note("bad type " + type);
      p.types[name] = type;
      continue;
    }
    if (line.rfind("# HELP ", 0) == 0 || line.empty()) continue;
    if (line[0] == '#') continue;  // a comment
    const std::size_t brace = line.find('{');
    const std::size_t space = brace == std::string::npos ? line.find(' ') : line.rfind("} ") + 1;
    const std::string name = line.substr(0, std::min(brace, line.find(' ')));
    if (!std::regex_match(name, name_re)) note("bad sample name");
    // A histogram's samples are its name with _bucket, _sum or _count.
    std::string family = name;
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string base =
          name.substr(0, name.size() - std::min(name.size(), std::strlen(suffix)));
      if (!p.types.count(name) && name.size() > base.size() &&
          name.compare(base.size(), std::string::npos, suffix) == 0 && p.types.count(base) &&
          (p.types.at(base) == "histogram" || p.types.at(base) == "summary")) {
        family = base;
      }
    }
    if (!p.types.count(family)) note(name + " has no TYPE line before it");
    if (brace != std::string::npos) {
      std::string labels = line.substr(brace + 1, space - brace - 2);
      while (!labels.empty()) {
        std::smatch m;
        if (!std::regex_search(labels, m, label_re) || m.position(0) != 0) {
          note("bad labels: " + labels);
          break;
        }
        labels = labels.substr(static_cast<std::size_t>(m.length(0)));
        if (!labels.empty() && labels[0] == ',') labels = labels.substr(1);
      }
    }
    const std::string value = line.substr(space + 1);
    char* end = nullptr;
    const double v = value == "+Inf"  ? INFINITY
                     : value == "NaN" ? NAN
                                      : std::strtod(value.c_str(), &end);
    if (end != nullptr && *end != '\0') note("bad value " + value);
    p.samples[line.substr(0, space)] = v;
  }
  return p;
}

}  // namespace armlab::testing
