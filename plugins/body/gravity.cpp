// body/gravity: a uniform body acceleration, made by the kernel from the scene's top-level
// `gravity:` key (docs/interface.md) and run after the laws, in post_force.
#include <granframe/plugin.hpp>

namespace granframe {
namespace {

class Gravity final : public Component {
 public:
  static void declare(Declaration& d) {
    d.summary("Uniform body acceleration (the scene's top-level `gravity:` key).");
    d.vec3("acceleration").unit("m/s^2").doc("body acceleration vector").def(Vec3(0, 0, -9.81));
  }
  void configure(const Params& p) override { g_ = p.vec3("acceleration"); }
  PhaseMask phases() const override { return phase_bit(Phase::post_force); }
  void run(Phase, Context& ctx) override {
    auto& p = ctx.particles;
    for (std::size_t i = 0; i < p.owned(); ++i) p.force[i] += p.mass[i] * g_;
  }

 private:
  Vec3 g_ = Vec3::Zero();
};

}  // namespace
}  // namespace granframe

GRANFRAME_PLUGIN("body", "0.1.0", [](granframe::Registry& r) {
  r.add<granframe::Gravity>("body/gravity", granframe::Kind::boundary);
})
