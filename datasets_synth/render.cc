#include "datasets_synth/render.h"

namespace pt::synth {

bool RenderOptions::Check(std::string* why) const {
  (void)why;
  return true;
}

Status RenderShotImages(const SynthShot&, const Scene&, const RenderOptions&, const std::string&,
                        const ProgressFn&) {
  return Status::Fail("images: the renderer is not finished yet");
}

}  // namespace pt::synth
