// Writes particle and contact snapshots (paths fixed by docs/interface.md).
#include <granframe/snapshot.hpp>

#include <fmt/format.h>

namespace granframe {

std::string snapshot_name(std::int64_t step) { return fmt::format("{:010d}", step); }

namespace {
std::span<const double> flat(const std::vector<Vec3>& v) {
  return {v.empty() ? nullptr : v[0].data(), v.size() * 3};
}
}  // namespace

void write_walls(h5::Group g, const Domain& d) {
  std::vector<Vec3> wp, wn, wv, wf;
  std::vector<double> area;
  std::vector<std::int32_t> frictionless;
  std::string names;
  for (auto& w : d.walls) {
    wp.push_back(w.point);
    wn.push_back(w.normal);
    wv.push_back(w.velocity);
    wf.push_back(w.force);
    area.push_back(w.area);
    frictionless.push_back(w.frictionless);
    names += (names.empty() ? "" : ",") + w.name;
  }
  const std::size_t n = d.walls.size();
  g.write("point", flat(wp), {n, 3});
  g.write("normal", flat(wn), {n, 3});
  g.write("velocity", flat(wv), {n, 3});
  g.write("force", flat(wf), {n, 3});
  g.write("area", std::span<const double>(area), {n});
  g.write("frictionless", std::span<const std::int32_t>(frictionless), {n});
  g.set_attr("names", names);
}

void write_snapshot(const Context& ctx, h5::Group& root) {
  const auto& p = ctx.particles;
  h5::Group g = root.group("snapshots/" + snapshot_name(ctx.step));
  g.set_attr("step", static_cast<std::int64_t>(ctx.step));
  g.set_attr("time", ctx.time);
  const std::size_t n = p.owned();
  h5::Group pg = g.group("particles");
  pg.write("id", std::span<const std::int64_t>(p.id.data(), n), {n});
  pg.write("position", flat(p.position).first(3 * n), {n, 3});
  pg.write("velocity", flat(p.velocity).first(3 * n), {n, 3});
  pg.write("angular_velocity", flat(p.angular_velocity).first(3 * n), {n, 3});
  pg.write("radius", std::span<const double>(p.radius.data(), n), {n});
  pg.write("material", std::span<const std::int32_t>(p.material.data(), n), {n});
  for (auto& f : p.fields()) {
    const std::size_t c = static_cast<std::size_t>(f.components);
    pg.write("field/" + f.name, std::span<const double>(f.values.data(), n * c), c == 1 ? h5::Dims{n} : h5::Dims{n, c});
  }

  // Only interacting pairs are bonds; candidates merely near each other are not written.
  std::vector<std::int64_t> ci, cj;
  std::vector<double> fn, fc, gap, vol;
  std::vector<Vec3> ft, bi, bj, nn;
  auto collect = [&](const ContactTable& t) {
    const int vs = t.find_state("bridge_volume");
    for (std::size_t c = 0; c < t.size(); ++c) {
      if (!t.active[c]) continue;
      const Index i = t.i[c], j = t.j[c];
      ci.push_back(p.id[i]);
      cj.push_back(t.walls() ? -(std::int64_t(j) + 1) : p.id[j]);
      fn.push_back(t.normal_force(c));
      fc.push_back(t.fn_cohesion[c]);
      gap.push_back(t.gap[c]);
      ft.push_back(t.ft[c]);
      nn.push_back(t.normal[c]);
      bi.push_back(branch_i(p.radius[i], t.gap[c], t.normal[c]));
      bj.push_back(t.walls() ? Vec3::Zero() : branch_j(p.radius[j], t.gap[c], t.normal[c]));
      vol.push_back(vs >= 0 ? t.state(vs)[c] : 0.0);
    }
  };
  collect(ctx.pairs);
  collect(ctx.wall_contacts);
  const std::size_t m = ci.size();
  h5::Group cg = g.group("contacts");
  cg.write("i", std::span<const std::int64_t>(ci), {m});
  cg.write("j", std::span<const std::int64_t>(cj), {m});
  cg.write("normal_force", std::span<const double>(fn), {m});
  cg.write("normal_force_cohesive", std::span<const double>(fc), {m});
  cg.write("tangential_force", flat(ft), {m, 3});
  cg.write("normal", flat(nn), {m, 3});
  cg.write("gap", std::span<const double>(gap), {m});
  cg.write("branch_i", flat(bi), {m, 3});
  cg.write("branch_j", flat(bj), {m, 3});
  cg.write("bridge_volume", std::span<const double>(vol), {m});
  cg.set_dataset_attr("normal_force", "unit", "N");
  cg.set_dataset_attr("normal_force", "doc", "total normal force, positive compressive, negative tensile");
  cg.set_dataset_attr("tangential_force", "unit", "N");
  cg.set_dataset_attr("tangential_force", "doc", "tangential force on i");
  cg.set_dataset_attr("j", "doc", "global id of j, or -(wall index + 1) for a wall");

  // Walls, so that post-hoc analysis knows the box (packing fraction, stresses on walls).
  write_walls(g.group("walls"), ctx.domain);
  const Box& b = ctx.domain.box;
  g.set_attr("box", fmt::format("{} {} {} {} {} {}", b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]));
  g.set_attr("periodic", fmt::format("{} {} {}", int(ctx.domain.periodic[0]), int(ctx.domain.periodic[1]), int(ctx.domain.periodic[2])));
}

}  // namespace granframe
