#pragma once
// Drift-free tracking: each track's position is refined against the patch it had where it was
// first seen (its anchor), with an affine warp and a photometrically normalised error, after
// frame-to-frame KLT has put it close. This is Shi and Tomasi's "Good features to track" (1994):
// translation between consecutive frames, an affine model against the first frame, and the
// dissimilarity to the first frame as the test that drops a track gone wrong.
//
// Frame-to-frame KLT adds a small independent error at every step, so a track's error grows with
// its age like a random walk (bench/track_accuracy.py: on a simulated V1_01 flight the median
// error is 0.08 px after one frame and 0.37 px after 20). Matching the anchor patch directly
// does not accumulate: the affine warp absorbs the patch's change of shape as the view moves, and
// normalising both patches to zero mean and unit variance its change of brightness
// (auto-exposure). The alignment is inverse compositional (Baker and Matthews, "Lucas-Kanade 20
// years on"): the anchor's gradients and Gauss-Newton matrix are computed once, when the anchor
// is taken, so an iteration costs one bilinear sampling of the patch.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace supervins::features {

struct AnchorRefinerOptions {
  /// Side of the anchor patch [px], odd.
  int window = 21;
  /// A refinement moving the point farther than this [px] from KLT's position is not trusted:
  /// the track is re-anchored at KLT's position instead.
  double max_shift_px = 2.0;
  /// Zero-mean normalised cross-correlation between the anchor patch and the aligned current
  /// one; below it the track no longer looks like what it started on and is dropped.
  double min_correlation = 0.7;
  /// Gauss-Newton iterations at most; stop earlier when the point moves less than `epsilon_px`.
  int max_iterations = 30;
  double epsilon_px = 0.005;
};

/// A track's anchor: its patch where it was first seen, normalised, with what the alignment
/// needs of it precomputed. Reusing one (makeAnchor into it) keeps its allocations.
struct AnchorPatch {
  std::vector<float> values;  ///< window x window, zero mean, unit variance, row major
  std::vector<float> gx, gy;  ///< their gradients
  Eigen::Matrix<double, 6, 6> hessian_inverse = Eigen::Matrix<double, 6, 6>::Zero();
  bool usable = false;  ///< false where the patch is too flat to align
};

enum class AnchorOutcome : std::uint8_t {
  kRefined,   ///< the point was moved to where the anchor patch aligns
  kReanchor,  ///< the alignment failed or moved too far: keep KLT's point, take a new anchor there
  kDrop,      ///< the patch no longer matches its anchor: drop the track
};

class AnchorPatchRefiner {
 public:
  /// Throws std::invalid_argument for an even or too small window or out-of-range thresholds.
  explicit AnchorPatchRefiner(const AnchorRefinerOptions& options = {});

  const AnchorRefinerOptions& options() const { return options_; }

  /// The anchor of the point `p` in the 8-bit grey `image` (sampled bilinearly around p; pixels
  /// beyond the border replicate it).
  void makeAnchor(const cv::Mat& image, cv::Point2f p, AnchorPatch& anchor);

  /// Aligns `anchor` with the 8-bit grey `image` around `p` (KLT's position) and, when the
  /// outcome is kRefined, moves `p` to the anchor point's position under the found warp.
  /// `correlation`, when given, receives the aligned patches' correlation (-1 when the alignment
  /// failed: an unusable anchor, a patch leaving the image, a degenerate warp).
  AnchorOutcome refine(const AnchorPatch& anchor, const cv::Mat& image, cv::Point2f& p,
                       double* correlation = nullptr);

 private:
  AnchorRefinerOptions options_;
  cv::Mat scratch_;              // the anchor's samples with a one-pixel border, reused
  std::vector<float> samples_;   // the current patch under the warp, reused
};

}  // namespace supervins::features
