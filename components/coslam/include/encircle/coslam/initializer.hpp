#pragma once
/// @file
/// Multi-camera initialisation of the CoSLAM map with AR-tag scale and world frame
/// (seed 000 §III-A, §III-A.1). All cameras look at the same scene:
///  1. features of camera 0 are matched to every other camera by descriptor (mutual best
///     Hamming match with a ratio test);
///  2. the pair (0, 1) gives the relative pose from the essential matrix (RANSAC, then
///     cv::recoverPose's cheirality test), the map frame is camera 0's with |t₀₁| = 1;
///  3. cameras 2… are registered by robust PnP to the points of the pair (0, 1) they share;
///  4. matches of all pairs are merged into multi-view tracks, triangulated, refined with a
///     bundle adjustment over all cameras and points, and gated by the χ² of their views;
///  5. the corners of the ArUco markers seen by two or more cameras are triangulated in the map
///     frame and registered to their known world coordinates by Umeyama's similarity
///     (s, R, t) (seed 000: "the scaling factor s and the rigid transformation are solved by
///     registering the 3D coordinates of the AR tags in F_C and F_W");
///  6. every pose and point is mapped into the world frame (metres).
/// Pure function over extracted features and marker corners (the pipeline does the imaging),
/// so it is tested on synthetic correspondences as well as on rendered images.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "encircle/coslam/bundle_adjustment.hpp"
#include "encircle/coslam/geometry.hpp"
#include "encircle/coslam/map.hpp"
#include "encircle/feature_tracker/markers.hpp"

namespace cv {
class Mat;
}

namespace encircle::coslam {

/// A marker with known world coordinates (its four corners in cv::aruco order: top-left,
/// top-right, bottom-right, bottom-left of the printed square seen from the front).
struct KnownMarker {
  int id = 0;
  std::array<Eigen::Vector3d, 4> corners_world{};
};

/// The AR-tag detector and its observations: the front-end's library (encircle::marker_detector,
/// feature_tracker/markers.hpp), shared with the robots' feature_tracker.
using feature_tracker::detect_markers;
using feature_tracker::MarkerDetectorOptions;
using feature_tracker::MarkerObservation;

/// One feature of one camera at the initialisation instant.
struct InitFeature {
  std::uint64_t track_id = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();  ///< undistorted pixel
  PointDescriptor descriptor{};
};

/// What the initialiser gets from one camera.
struct InitCamera {
  geometry::CameraModel camera;  ///< the ideal (undistorted) model of the pixels below
  std::vector<InitFeature> features;
  std::vector<MarkerObservation> markers;  ///< undistorted corners
};

/// Initialisation settings.
struct InitializerOptions {
  std::vector<KnownMarker> markers;     ///< world coordinates of the tags (required)
  int min_markers = 2;                  ///< tags triangulated in ≥ 2 cameras needed for the fit
  double max_tag_rms_m = 0.02;          ///< Umeyama residual RMS gate, world metres
  int max_hamming = 60;                 ///< bits of 256: a match must be at least this close
  double ratio = 0.8;                   ///< best / second-best Hamming distance
  int min_matches = 40;                 ///< per camera pair with camera 0
  double essential_threshold_px = 1.0;  ///< RANSAC epipolar distance (px)
  double essential_confidence = 0.999;
  double pixel_sigma_px = 1.0;            ///< noise of a feature position
  double false_alarm_probability = 1e-3;  ///< α of the view gates χ²₂(1 − α)
  double min_parallax_rad = 0.02;         ///< points with less parallax are not mapped (≈ 1.1°)
  int min_points = 60;                    ///< fewer triangulated points: initialisation fails
  bool bundle_adjust = true;              ///< refine cameras and points before the tag fit
  BaOptions ba;                           ///< settings of that refinement

  /// Throws InvalidArgument naming the field (scope "coslam.init").
  void validate() const;
};

/// An initial map point.
struct InitPoint {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  std::vector<std::uint64_t> track_id;  ///< per camera (0 = not seen)
  std::vector<int> feature_index;       ///< per camera index into InitCamera::features (−1)
};

/// Diagnostics of one camera pair (0, k).
struct InitPairStats {
  int camera = 0;   ///< k
  int matches = 0;  ///< descriptor matches with camera 0
  int inliers = 0;  ///< essential-matrix (k = 1) or PnP (k ≥ 2) inliers
};

/// The initial map in the world frame.
struct InitResult {
  bool ok = false;
  std::string failure;                            ///< why not ok
  std::vector<Eigen::Isometry3d> T_camera_world;  ///< per camera, world frame
  std::vector<InitPoint> points;                  ///< world frame
  Similarity3 map_to_world;                       ///< the tag registration (s: metres per map unit)
  SimilarityFit tag_fit;                          ///< its residuals (world metres)
  std::vector<int> marker_ids_used;
  std::vector<InitPairStats> pairs;
  double ba_final_rms_px = 0.0;  ///< after the bundle adjustment (0 if off)
};

/// Matches two descriptor sets: mutual best Hamming distance ≤ max_hamming, best < ratio ×
/// second best. Returns (index in a, index in b) pairs.
std::vector<std::pair<int, int>> match_descriptors(std::span<const PointDescriptor> a,
                                                   std::span<const PointDescriptor> b,
                                                   int max_hamming, double ratio);

/// Hamming distance of two 256-bit descriptors: the feature tracker's (one implementation for
/// the tracker's re-check and every CoSLAM match).
using feature_tracker::hamming_distance;

/// Builds the initial map (see the file comment). Needs two or more cameras.
/// Throws InvalidArgument on invalid options or inputs (fewer than two cameras, no markers).
InitResult initialize_map(std::span<const InitCamera> cameras, const InitializerOptions& options);

}  // namespace encircle::coslam
