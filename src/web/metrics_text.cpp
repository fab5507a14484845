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
  family(name, help, "counter");
  sample(name, value, labels);
}

void MetricsText::gauge(std::string_view name, std::string_view help, double value,
                        const Labels& labels) {
  family(name, help, "gauge");
  sample(name, value, labels);
}

void MetricsText::histogram(std::string_view name, std::string_view help,
                            const std::vector<double>& bounds, const std::vector<double>& at_most,
                            double count, double sum) {
  family(name, help, "histogram");
  const std::string base(name);
  for (std::size_t i = 0; i < bounds.size() && i < at_most.size(); ++i) {
    char le[32];  // (six digits: a bound is a round number, and its label reads as one)
    std::snprintf(le, sizeof le, "%.6g", bounds[i]);
    sample(base + "_bucket", at_most[i], {{"le", le}});
  }
  sample(base + "_bucket", count, {{"le", "+Inf"}});
  sample(base + "_sum", sum, {});
  sample(base + "_count", count, {});
}

void MetricsText::family(std::string_view name, std::string_view help, std::string_view type) {
  if (family_ == name) return;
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

void MetricsText::sample(std::string_view name, double value, const Labels& labels) {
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
