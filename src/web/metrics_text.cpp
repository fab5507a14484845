#include "armlab/web/metrics_text.hpp"

#include <cmath>
#include <cstdio>

namespace armlab::web {

namespace {

// A label value: backslash, double quote and newline escaped.
void append_escaped(std::string& out, std::string_view v) {
  for (const char c : v) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
}

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "NaN";
  } else if (std::isinf(v)) {
    out += v > 0 ? "+Inf" : "-Inf";
  } else {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    out += buf;
  }
}

}  // namespace

void MetricsText::counter(std::string_view name, std::string_view help, double value,
                          const Labels& labels) {
  sample(name, help, "counter", value, labels);
}

void MetricsText::gauge(std::string_view name, std::string_view help, double value,
                        const Labels& labels) {
  sample(name, help, "gauge", value, labels);
}

void MetricsText::sample(std::string_view name, std::string_view help, std::string_view type,
                         double value, const Labels& labels) {
  if (family_ != name) {
    family_ = name;
    text_ += "# HELP ";
    text_ += name;
    text_ += ' ';
    for (const char c : help) {  // (HELP escapes only backslash and newline)
      if (c == '\\')
        text_ += "\\\\";
      else
        text_ += c == '\n' ? ' ' : c;
    }
    text_ += "\n# TYPE ";
    text_ += name;
    text_ += ' ';
    text_ += type;
    text_ += '\n';
  }
  text_ += name;
  if (!labels.empty()) {
    text_ += '{';
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if (i > 0) text_ += ',';
      text_ += labels[i].first;
      text_ += "=\"";
      append_escaped(text_, labels[i].second);
      text_ += '"';
    }
    text_ += '}';
  }
  text_ += ' ';
  append_number(text_, value);
  text_ += '\n';
}

}  // namespace armlab::web
