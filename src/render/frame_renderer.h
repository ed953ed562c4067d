// One picture of an environment's state: MuJoCo's renderer (mjr_*) on its own headless OpenGL
// context (gl_context.h), from the model's "track" camera, which follows the robot's centre of
// mass from the side. `edac render` draws its videos' frames with it and the Python env's
// render() its rgb_array frames, so both show a state the same way.
#pragma once
#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <string>

namespace edac::render {

class FrameRenderer {
 public:
  // Frames of width × height pixels of `model`, which must outlive the renderer. Throws
  // edac::Error for a size outside [1, 8192] or when no OpenGL context can be made (naming
  // the EGL step and the Debian packages).
  FrameRenderer(const mjModel* model, int width, int height);
  ~FrameRenderer();
  FrameRenderer(const FrameRenderer&) = delete;
  FrameRenderer& operator=(const FrameRenderer&) = delete;

  // Draws the state in `data` (its positions as mj_forward or a step left them), with
  // `overlay_values` beside `overlay_labels` in the top left corner when the labels are not
  // empty, and writes width × height RGB bytes into `rgb`, rows bottom to top (as OpenGL reads
  // them). The context is current only during the call, so any thread may call it, one at a time.
  void draw(const mjData* data, std::uint8_t* rgb, const std::string& overlay_labels = {},
            const std::string& overlay_values = {});

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Scene;
  const mjModel* model_;
  int width_, height_;
  std::unique_ptr<Scene> scene_;
};

}  // namespace edac::render
