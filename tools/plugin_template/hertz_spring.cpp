// elastic/hertz_spring: the template's second law, a Hertz normal repulsion (Hertz 1882),
// fn = 4/3 E* sqrt(R* delta) delta in overlap delta = -gap, R* = Ri Rj / (Ri + Rj); a flat wall
// counts as a sphere of infinite radius, R* = Ri. Adding it took this file and one line of
// CMakeLists.txt (docs/writing-a-plugin.md, "A second law").
#include <granframe/contact_model.hpp>
#include <granframe/plugin.hpp>

#include <cmath>

namespace {

class HertzSpring final : public granframe::ContactLawOf<HertzSpring> {
 public:
  static void declare(granframe::Declaration& d) {
    d.summary("Hertz normal repulsion fn = 4/3 E* sqrt(R* delta) delta while the spheres overlap by delta = -gap; "
              "R* = Ri Rj/(Ri + Rj), Ri against a wall.")
        .reference("example law of tools/plugin_template; Hertz, J. reine angew. Math. 92 (1882) 156");
    d.real("effective_modulus").unit("Pa").positive().doc(
        "E* = E / (2 (1 - nu^2)) for two spheres of one material (Young's modulus E, Poisson's ratio nu)");
  }

  void configure(const granframe::Params& p) override { modulus_ = p.real("effective_modulus"); }

  unsigned writes() const override { return fn_contact_column; }

  // The radii are read by sphere index: gathered first, in a loop of their own, so that the
  // arithmetic loop reads only the block's arrays and vectorises. On the wall table j is a wall.
  void rows(const granframe::Context& ctx, granframe::ContactRows& r) const {
    constexpr std::size_t B = granframe::ContactRows::kRows;
    const std::size_t m = r.size;
    const double* __restrict radius = ctx.particles.radius.data();
    alignas(64) double reduced_radius[B];
    if (r.walls)
      for (std::size_t k = 0; k < m; ++k) reduced_radius[k] = radius[r.i[k]];
    else
      for (std::size_t k = 0; k < m; ++k) {
        const double ri = radius[r.i[k]], rj = radius[r.j[k]];
        reduced_radius[k] = ri * rj / (ri + rj);
      }
    const double prefactor = 4.0 / 3.0 * modulus_;
    for (std::size_t k = 0; k < m; ++k) {
      const double overlap = granframe::simd::max(0.0, -r.gap[k]);  // a select: exactly 0 out of overlap
      r.fn_contact[k] += prefactor * std::sqrt(reduced_radius[k] * overlap) * overlap;
    }
  }

 private:
  double modulus_ = 0;
};

}  // namespace

GRANFRAME_PLUGIN("hertz", "0.1.0", [](granframe::Registry& r) {
  r.add<HertzSpring>("elastic/hertz_spring", granframe::Kind::interaction);
})
