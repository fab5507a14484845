#include "armlab/vision/tag_detector.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>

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
  if (!(min_decision_margin >= 0.0 && min_decision_margin <= 255.0)) {
    fail("min_decision_margin", min_decision_margin, "must be 0..255");
  }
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
  const FamilyMaker maker = family_maker(board_.tag_family);
  family_ = maker.create();
  destroy_family_ = maker.destroy;
  for (const auto& tag : board_.tags) {
    if (tag.id < 0 || tag.id >= static_cast<int>(family_->ncodes)) {
      const std::string message = "tag detector: board.yaml lists tag id " +
                                  std::to_string(tag.id) + ", but " + board_.tag_family +
                                  " has ids 0.." + std::to_string(family_->ncodes - 1) +
                                  "; fix the id in tags.list";
      destroy_family_(family_);
      throw ArmlabError(message);
    }
  }
  detector_ = apriltag_detector_create();
  apriltag_detector_add_family_bits(detector_, family_, options_.max_bits_corrected);
  detector_->nthreads = options_.threads;
  detector_->quad_decimate = 1.0f;  // tag cells are about 3 px at 1 m: no decimation
  detector_->quad_sigma = static_cast<float>(options_.quad_sigma_px);
  detector_->refine_edges = options_.refine_edges;
  detector_->decode_sharpening = options_.decode_sharpening;
}

TagDetector::~TagDetector() {
  apriltag_detector_destroy(detector_);
  destroy_family_(family_);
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
  out.clear();
  out.tags.reserve(board_.tags.size());
  out.unknown_ids.reserve(kReservedStrayIds);
  out.repeated_ids.reserve(board_.tags.size());

  image_u8_t im{grey->cols, grey->rows, static_cast<int32_t>(grey->step), grey->data};
  zarray_t* found = apriltag_detector_detect(detector_, &im);
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    if (d->decision_margin < options_.min_decision_margin) {
      ++out.weak;
      continue;
    }
    if (board_.find_tag(d->id) == nullptr) {
      if (!contains(out.unknown_ids, d->id)) out.unknown_ids.push_back(d->id);
      continue;
    }
    if (contains(out.repeated_ids, d->id)) continue;
    const auto same = std::find_if(out.tags.begin(), out.tags.end(),
                                   [&](const TagDetection& t) { return t.id == d->id; });
    if (same != out.tags.end()) {
      out.tags.erase(same);
      out.repeated_ids.push_back(d->id);
      continue;
    }
    TagDetection t;
    t.id = d->id;
    for (int k = 0; k < 4; ++k) t.corners_px[k] = to_frame_px(d->p[k]);
    t.centre_px = to_frame_px(d->c);
    t.decision_margin = d->decision_margin;
    t.hamming = d->hamming;
    out.tags.push_back(t);
  }
  apriltag_detections_destroy(found);
}

}  // namespace armlab::vision
