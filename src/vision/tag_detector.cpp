#include "armlab/vision/tag_detector.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/common/zarray.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>
#include <utility>

#include "armlab/core/errors.hpp"

namespace armlab::vision {
namespace {

// Ids of stray tags are rare; room for a few keeps detect() from allocating when one shows up.
constexpr std::size_t kReservedStrayIds = 16;

struct FamilyMaker {
  apriltag_family* (*create)();
  void (*destroy)(apriltag_family*);
};

// The families board.yaml may name (camera/board.cpp checks the name when it reads the file).
FamilyMaker family_maker(const std::string& name) {
  if (name == "tagStandard41h12") return {tagStandard41h12_create, tagStandard41h12_destroy};
  if (name == "tag36h11") return {tag36h11_create, tag36h11_destroy};
  if (name == "tag25h9") return {tag25h9_create, tag25h9_destroy};
  if (name == "tag16h5") return {tag16h5_create, tag16h5_destroy};
  throw ArmlabError(
      "tag detector: board.yaml names tag family '" + name +
      "', which the detector does not know; use tagStandard41h12, tag36h11, tag25h9 or tag16h5");
}

// The decode tables of one board: its own tags' codes with bits corrected, and the whole family
// exact, only to name stray tags. libapriltag's table holds every code with every pattern of up
// to `bits` flipped bits, three slots each: the whole of tagStandard41h12 with 2 bits is about 10
// million entries (170 MB, 0.6 s to build, a third of a lockstep `sim run`); the lab board's
// four codes make 20 thousand. A process builds the tables once per (family, bits, ids) and every
// detector shares them: decoding only reads them. The owner detector frees them (libapriltag
// frees a detector's families' tables with it).
class DecodeTables {
 public:
  DecodeTables(const FamilyMaker& maker, int bits_corrected, const std::vector<int>& ids)
      : full_(maker.create()), destroy_(maker.destroy), owner_(apriltag_detector_create()) {
    for (const int id : ids) codes_.push_back(full_->codes[id]);
    // The board's codes with the family's bit layout (the layout stays the full family's).
    board_ = *full_;
    board_.impl = nullptr;
    board_.ncodes = static_cast<uint32_t>(codes_.size());
    board_.codes = codes_.data();
    apriltag_detector_add_family_bits(owner_, &board_, bits_corrected);
    apriltag_detector_add_family_bits(owner_, full_, 0);
  }
  ~DecodeTables() {
    apriltag_detector_destroy(owner_);
    destroy_(full_);
  }
  DecodeTables(const DecodeTables&) = delete;
  DecodeTables& operator=(const DecodeTables&) = delete;

  apriltag_family* board() { return &board_; }
  apriltag_family* full() { return full_; }

 private:
  apriltag_family* full_;
  void (*destroy_)(apriltag_family*);
  std::vector<uint64_t> codes_;
  apriltag_family board_{};
  apriltag_detector* owner_;
};

std::atomic<int> tables_built{0};

// Lives until the process ends; detectors made from function-local statics are made after it
// and so destroyed before it.
DecodeTables& shared_tables(const std::string& name, int bits_corrected,
                            const std::vector<int>& ids) {
  static std::mutex mutex;
  static std::map<std::tuple<std::string, int, std::vector<int>>, std::unique_ptr<DecodeTables>>
      tables;
  const FamilyMaker maker = family_maker(name);
  const std::lock_guard lock(mutex);
  auto& entry = tables[{name, bits_corrected, ids}];
  if (!entry) {
    entry = std::make_unique<DecodeTables>(maker, bits_corrected, ids);
    ++tables_built;
  }
  return *entry;
}

bool contains(const std::vector<int>& ids, int id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

// libapriltag's pixel centres are at +0.5 (see the header).
Eigen::Vector2d to_frame_px(const double* p) {
  return Eigen::Vector2d(p[0] - 0.5, p[1] - 0.5);
}

}  // namespace

void TagDetectorOptions::validate() const {
  auto fail = [](const std::string& field, double value, const std::string& limit) {
    throw ArmlabError("tag detector option " + field + " = " + std::to_string(value) + ": " +
                      limit);
  };
  if (threads < 1 || threads > 64) fail("threads", threads, "must be 1..64");
  if (max_bits_corrected < 0 || max_bits_corrected > 3)
    fail("max_bits_corrected", max_bits_corrected, "must be 0..3");
  if (!(decode_sharpening >= 0.0 && decode_sharpening <= 2.0))
    fail("decode_sharpening", decode_sharpening, "must be 0..2");
  if (!(quad_sigma_px >= 0.0 && quad_sigma_px <= 5.0))
    fail("quad_sigma_px", quad_sigma_px, "must be 0..5 px");
  if (!(quad_decimate >= 1.0 && quad_decimate <= 4.0))
    fail("quad_decimate", quad_decimate, "must be 1..4");
  if (shadow_kernel_px < 3 || shadow_kernel_px > 63)
    fail("shadow_kernel_px", shadow_kernel_px, "must be 3..63 px");
  if (!(min_decision_margin >= 0.0 && min_decision_margin <= 255.0)) {
    fail("min_decision_margin", min_decision_margin, "must be 0..255");
  }
}

int tag_decode_tables_built() {
  return tables_built.load();
}

const TagDetection* TagDetections::find(int id) const {
  for (const auto& t : tags) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

TagDetector::TagDetector(const camera::BoardConfig& board, const TagDetectorOptions& options)
    : board_(board), options_(options) {
  options_.validate();
  if (board_.tags.empty())
    throw ArmlabError(
        "tag detector: board.yaml lists no tags; add the board's tags under tags.list");
  // The family's id range is known without its decode table; check the ids before building it.
  const FamilyMaker maker = family_maker(board_.tag_family);
  apriltag_family* bare = maker.create();
  const auto ncodes = static_cast<int>(bare->ncodes);
  maker.destroy(bare);
  for (const auto& tag : board_.tags) {
    if (tag.id < 0 || tag.id >= ncodes) {
      throw ArmlabError("tag detector: board.yaml lists tag id " + std::to_string(tag.id) +
                        ", but " + board_.tag_family + " has ids 0.." + std::to_string(ncodes - 1) +
                        "; fix the id in tags.list");
    }
  }
  for (const auto& tag : board_.tags) code_ids_.push_back(tag.id);
  std::sort(code_ids_.begin(), code_ids_.end());
  code_ids_.erase(std::unique(code_ids_.begin(), code_ids_.end()), code_ids_.end());
  DecodeTables& tables = shared_tables(board_.tag_family, options_.max_bits_corrected, code_ids_);
  board_family_ = tables.board();
  apriltag_family* full = tables.full();
  detector_ = apriltag_detector_create();
  // Attached without apriltag_detector_add_family_bits, which would tie the tables' life to this
  // detector.
  zarray_add(detector_->tag_families, &board_family_);
  zarray_add(detector_->tag_families, &full);
  detector_->nthreads = options_.threads;
  detector_->quad_decimate = static_cast<float>(options_.quad_decimate);
  detector_->quad_sigma = static_cast<float>(options_.quad_sigma_px);
  detector_->refine_edges = options_.refine_edges;
  detector_->decode_sharpening = options_.decode_sharpening;
}

TagDetector::~TagDetector() {
  zarray_clear(detector_->tag_families);
  apriltag_detector_destroy(detector_);
}

void TagDetector::detect(const cv::Mat& image, TagDetections& out) {
  const cv::Mat* grey = &image;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, grey_, cv::COLOR_BGR2GRAY);
    grey = &grey_;
  } else if (image.type() != CV_8UC1) {
    throw ArmlabError("tag detector: the image must be 8-bit BGR or grey (OpenCV type " +
                      std::to_string(image.type()) + " given)");
  }
  const image_u8_t im{grey->cols, grey->rows, static_cast<int32_t>(grey->step), grey->data};
  detect_grey(im, out);
  if (options_.quad_decimate > 1.0) {
    detector_->quad_decimate = 1.0f;
    if (options_.full_resolution_retry && out.tags.size() < board_.tags.size()) {
      detect_grey(im, retry_);
      if (retry_.tags.size() > out.tags.size()) std::swap(out, retry_);
    }
    if (options_.refine_at_full_resolution) refine_at_full_resolution(*grey, out);
    detector_->quad_decimate = static_cast<float>(options_.quad_decimate);
  }
  if (options_.shadow_retry && out.tags.size() < board_.tags.size()) detect_in_shadow(*grey, out);
}

void TagDetector::detect_in_shadow(const cv::Mat& grey, TagDetections& out) {
  const cv::Mat kernel = cv::getStructuringElement(
      cv::MORPH_RECT, cv::Size(options_.shadow_kernel_px, options_.shadow_kernel_px));
  cv::morphologyEx(grey, white_level_, cv::MORPH_CLOSE, kernel);
  // The paper reads about 230 wherever it lies, in light or shade.
  cv::divide(grey, cv::max(white_level_, 1), flattened_, 230.0, CV_8U);
  const image_u8_t im{flattened_.cols, flattened_.rows, static_cast<int32_t>(flattened_.step),
                      flattened_.data};
  detector_->quad_decimate = 1.0f;
  detect_grey(im, retry_);
  detector_->quad_decimate = static_cast<float>(options_.quad_decimate);
  for (const TagDetection& t : retry_.tags) {
    if (out.find(t.id) == nullptr && !contains(out.repeated_ids, t.id)) out.tags.push_back(t);
  }
}

void TagDetector::refine_at_full_resolution(const cv::Mat& grey, TagDetections& out) {
  const cv::Rect image_box(0, 0, grey.cols, grey.rows);
  for (TagDetection& t : out.tags) {
    Eigen::Vector2d lo = t.corners_px[0], hi = t.corners_px[0];
    for (const auto& c : t.corners_px) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    // The printed tag reaches 2 of the border's 5 cells beyond it on each side; half the border's
    // width more keeps the white around it in the crop, so the border is a whole quad there.
    const double margin = 0.5 * (hi - lo).maxCoeff() + 4.0;
    const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(lo.x() - margin)),
                                            static_cast<int>(std::floor(lo.y() - margin))),
                                  cv::Point(static_cast<int>(std::ceil(hi.x() + margin)) + 1,
                                            static_cast<int>(std::ceil(hi.y() + margin)) + 1)) &
                         image_box;
    if (box.empty()) continue;
    const cv::Mat crop = grey(box);
    image_u8_t im{crop.cols, crop.rows, static_cast<int32_t>(crop.step), crop.data};
    zarray_t* found = apriltag_detector_detect(detector_, &im);
    const Eigen::Vector2d offset(box.x, box.y);
    for (int i = 0; i < zarray_size(found); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found, i, &d);
      if (d->family != board_family_ || code_ids_[static_cast<std::size_t>(d->id)] != t.id ||
          d->decision_margin < options_.min_decision_margin) {
        continue;
      }
      for (int k = 0; k < 4; ++k) t.corners_px[k] = to_frame_px(d->p[k]) + offset;
      t.centre_px = to_frame_px(d->c) + offset;
      t.decision_margin = d->decision_margin;
      t.hamming = d->hamming;
      break;
    }
    apriltag_detections_destroy(found);
  }
}

void TagDetector::detect_grey(const image_u8_t& grey, TagDetections& out) {
  out.clear();
  out.tags.reserve(board_.tags.size());
  out.unknown_ids.reserve(kReservedStrayIds);
  out.repeated_ids.reserve(board_.tags.size());
  // libapriltag takes a non-const image but only reads it.
  image_u8_t im = grey;
  zarray_t* found = apriltag_detector_detect(detector_, &im);
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    // A board tag decodes in both tables; its copy from the whole family's is dropped.
    const bool board_code = d->family == board_family_;
    const int id = board_code ? code_ids_[static_cast<std::size_t>(d->id)] : d->id;
    if (!board_code && board_.find_tag(id) != nullptr) continue;
    if (d->decision_margin < options_.min_decision_margin) {
      ++out.weak;
      continue;
    }
    if (!board_code) {
      if (!contains(out.unknown_ids, id)) out.unknown_ids.push_back(id);
      continue;
    }
    if (contains(out.repeated_ids, id)) continue;
    const auto same = std::find_if(out.tags.begin(), out.tags.end(),
                                   [&](const TagDetection& t) { return t.id == id; });
    if (same != out.tags.end()) {
      out.tags.erase(same);
      out.repeated_ids.push_back(id);
      continue;
    }
    TagDetection t;
    t.id = id;
    for (int k = 0; k < 4; ++k) t.corners_px[k] = to_frame_px(d->p[k]);
    t.centre_px = to_frame_px(d->c);
    t.decision_margin = d->decision_margin;
    t.hamming = d->hamming;
    out.tags.push_back(t);
  }
  apriltag_detections_destroy(found);
}

}  // namespace armlab::vision
