#include "lensmodel/frame_vignetting.h"

#include "lensmodel/shot_lens.h"

namespace pt {

Result<FrameVignetting> ComputeFrameVignetting(const std::string& shot_dir, long long frame,
                                               double tstop_override, int threads) {
  using R = Result<FrameVignetting>;
  auto shading = LoadShotShading(shot_dir);
  if (!shading.ok()) return R::Fail(shading.error());
  auto shot = ShotLens::Load(shot_dir);
  if (!shot.ok()) return R::Fail(shot.error());
  auto row = shot->LensRowForFrame(frame);
  if (!row.ok()) return R::Fail(row.error());
  auto params = shot->ParamsAtFrame(frame);
  if (!params.ok()) return R::Fail(params.error());
  FrameVignetting out;
  out.manifest = shot->manifest();
  out.type = shading->type();
  out.row = *row;
  out.params = *params;
  out.tstop = tstop_override > 0 ? tstop_override : row->tstop;
  const VignetteGrid grid{out.manifest.width, out.manifest.height, out.manifest.pixel_pitch_mm,
                          params->cx_mm, params->cy_mm};
  out.v = VignettingMap(*shading, grid, out.tstop, threads);
  return out;
}

}  // namespace pt
