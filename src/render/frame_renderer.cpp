#include "render/frame_renderer.h"

#include <algorithm>

#include "core/error.h"
#include "render/gl_context.h"

namespace edac::render {

// The GL context and MuJoCo's scene and GPU-side context on it; MuJoCo's are freed first, with
// their context current.
struct FrameRenderer::Scene {
  GlContext gl;
  mjModel* sized = nullptr;  // a copy of the model with the offscreen buffer enlarged to the frame's size
  mjvScene scene;
  mjrContext context;
  mjvOption option;
  mjvCamera camera;

  Scene(const mjModel* model, int width, int height) {
    sized = mj_copyModel(nullptr, model);
    require(sized != nullptr, "cannot copy the MuJoCo model for rendering");
    sized->vis.global.offwidth = std::max(sized->vis.global.offwidth, width);
    sized->vis.global.offheight = std::max(sized->vis.global.offheight, height);
    mjv_defaultScene(&scene);
    mjr_defaultContext(&context);
    mjv_defaultOption(&option);
    mjv_defaultCamera(&camera);
    mjv_makeScene(sized, &scene, 2000);
    // Software rendering draws every shadow and reflection pass on the CPU: without them a
    // frame takes a fraction of the time, and the side view loses little.
    scene.flags[mjRND_SHADOW] = 0;
    scene.flags[mjRND_REFLECTION] = 0;
    mjr_makeContext(sized, &context, mjFONTSCALE_150);
    mjr_setBuffer(mjFB_OFFSCREEN, &context);
    if (context.offWidth < width || context.offHeight < height) {
      free_mujoco();
      throw Error("MuJoCo's offscreen buffer is " + std::to_string(context.offWidth) + "x" +
                  std::to_string(context.offHeight) + ", smaller than the frame");
    }
    const int track = mj_name2id(model, mjOBJ_CAMERA, "track");
    if (track >= 0) {
      camera.type = mjCAMERA_FIXED;
      camera.fixedcamid = track;
    } else {  // a model without one: follow the first body from the side
      camera.type = mjCAMERA_TRACKING;
      camera.trackbodyid = 1;
      camera.distance = 4.0;
      camera.elevation = -20;
    }
    gl.release();
  }
  ~Scene() {
    try {
      gl.make_current();
    } catch (const Error&) {  // not current anywhere else unless a draw is running: nothing better to do
    }
    free_mujoco();
  }
  void free_mujoco() {
    mjr_freeContext(&context);
    mjv_freeScene(&scene);
    mj_deleteModel(sized);
    sized = nullptr;
  }
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
};

FrameRenderer::FrameRenderer(const mjModel* model, int width, int height) : model_(model), width_(width), height_(height) {
  // Bounded so that a mistyped size is an error, not a gigabyte framebuffer.
  require(width >= 1 && width <= 8192 && height >= 1 && height <= 8192,
          "frame size " + std::to_string(width) + "x" + std::to_string(height) + " is outside 1..8192 pixels");
  scene_ = std::make_unique<Scene>(model, width, height);
}

FrameRenderer::~FrameRenderer() = default;

void FrameRenderer::draw(const mjData* data, std::uint8_t* rgb, const std::string& overlay_labels,
                         const std::string& overlay_values) {
  Scene& s = *scene_;
  s.gl.make_current();
  const mjrRect viewport{0, 0, width_, height_};
  mjv_updateScene(model_, const_cast<mjData*>(data), &s.option, nullptr, &s.camera, mjCAT_ALL, &s.scene);
  mjr_render(viewport, &s.scene, &s.context);
  if (!overlay_labels.empty())
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, overlay_labels.c_str(), overlay_values.c_str(), &s.context);
  mjr_readPixels(rgb, nullptr, viewport, &s.context);
  s.gl.release();
}

}  // namespace edac::render
