// A headless OpenGL context for MuJoCo's renderer: EGL on Mesa's surfaceless platform, so it
// works with no display and no GPU (llvmpipe renders in software), and uses a GPU's driver when
// there is one.
#pragma once

namespace edac::render {

class GlContext {
 public:
  // Creates the context and makes it current on this thread. Throws edac::Error naming the
  // EGL step that failed and the Debian packages that provide it.
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Makes the context current on the calling thread (a context is current on one thread at a
  // time: release() it on the thread that used it first). Throws edac::Error when EGL refuses.
  void make_current();
  // Leaves the calling thread without a current context.
  void release() noexcept;

 private:
  void* display_ = nullptr;
  void* context_ = nullptr;
};

}  // namespace edac::render
