#pragma once
/// @file
/// The rendering parameters of a simulated camera, declared once for sim_camera and
/// sim_stereo_camera (whose two images are rendered alike) and bound straight into the
/// Renderer's options: a doc and a rule (RendererOptions::validate) each exist once; the
/// defaults are the component's RendererOptions. For component bindings: it declares through
/// encircle::runtime's ParamDecl (sim_camera_core itself does not depend on the runtime).
#include <functional>
#include <string>

#include "encircle/runtime/params.hpp"
#include "encircle/sim_camera/renderer.hpp"

namespace encircle::sim_camera {

/// jpeg_quality, colour, noise_sigma_dn, exposure_time_s, max_blur_px, psf_sigma_px, the exposure
/// drift (exposure_gain_amplitude, exposure_offset_amplitude_dn, exposure_period_s) and
/// timestamp_jitter_sigma_s, bound into the RendererOptions `renderer` returns.
template <class P>
void declare_rendering(runtime::ParamDecl<P>& d, std::function<RendererOptions&(P&)> renderer) {
  d.template param_at<int>(
      "jpeg_quality", [renderer](P& p) -> int& { return renderer(p).jpeg_quality; }, "1",
      "JPEG quality");
  d.template param_at<bool>(
      "colour", [renderer](P& p) -> bool& { return renderer(p).colour; }, "",
      "BGR images (false: grey, cheaper; the ball detector needs colour)");
  d.template param_at<double>(
      "noise_sigma_dn", [renderer](P& p) -> double& { return renderer(p).noise_sigma_dn; },
      "grey levels", "sensor noise σ");
  d.template param_at<double>(
      "exposure_time_s", [renderer](P& p) -> double& { return renderer(p).exposure_time_s; }, "s",
      "motion blur exposure (0: none)");
  d.template param_at<double>(
      "max_blur_px", [renderer](P& p) -> double& { return renderer(p).max_blur_px; }, "px",
      "cap on the motion blur length");
  d.template param_at<double>(
      "psf_sigma_px", [renderer](P& p) -> double& { return renderer(p).psf_sigma_px; }, "px",
      "optical (Gaussian) blur σ (0: none)");
  d.template param_at<double>(
      "exposure_gain_amplitude",
      [renderer](P& p) -> double& { return renderer(p).exposure_gain_amplitude; }, "1",
      "auto-exposure drift: gain(t) = 1 + a·sin(2πt/T + φ), a as a fraction (0: constant)");
  d.template param_at<double>(
      "exposure_offset_amplitude_dn",
      [renderer](P& p) -> double& { return renderer(p).exposure_offset_amplitude_dn; },
      "grey levels", "auto-exposure drift: offset(t) = b·sin(2πt/(1.618·T) + φ'), b (0: none)");
  d.template param_at<double>(
      "exposure_period_s", [renderer](P& p) -> double& { return renderer(p).exposure_period_s; },
      "s", "T of the exposure drift");
  d.template param_at<double>(
      "timestamp_jitter_sigma_s",
      [renderer](P& p) -> double& { return renderer(p).timestamp_jitter_sigma_s; }, "s",
      "stamp jitter σ (a stereo pair: one draw for both images)");
}

}  // namespace encircle::sim_camera
