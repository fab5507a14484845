#pragma once
// The Prometheus text exposition format (version 0.0.4), written by hand: a family's # HELP and
// # TYPE lines once, then its samples, label values escaped. Names are the caller's to choose
// well (armlabd_<what>_<unit>[_total]); docs/fleet.md lists them.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace armlab::web {

using Labels = std::vector<std::pair<std::string, std::string>>;

class MetricsText {
 public:
  // A sample of a counter (only ever rises) or a gauge. Samples of one family must come together;
  // the first one writes its HELP and TYPE.
  void counter(std::string_view name, std::string_view help, double value,
               const Labels& labels = {});
  void gauge(std::string_view name, std::string_view help, double value, const Labels& labels = {});
  // A histogram: `at_most[i]` observations were at most `bounds[i]` (rising), `count` in all,
  // summing to `sum`; writes the _bucket (with le="+Inf"), _sum and _count samples.
  void histogram(std::string_view name, std::string_view help, const std::vector<double>& bounds,
                 const std::vector<double>& at_most, double count, double sum);

  const std::string& text() const { return text_; }

 private:
  void family(std::string_view name, std::string_view help, std::string_view type);
  void sample(std::string_view name, double value, const Labels& labels);
  std::string text_;
  std::string family_;
};

}  // namespace armlab::web
