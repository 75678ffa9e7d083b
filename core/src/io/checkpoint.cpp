// Checkpoints (write, resume) and the snapshot-to-state path of `granframe analyze`.
#include "run/simulation.hpp"

#include <granframe/snapshot.hpp>
#include <granframe/version.hpp>

#include <fmt/format.h>

#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>

namespace granframe {

namespace {

std::span<const double> flat(const std::vector<Vec3>& v) { return {v.empty() ? nullptr : v[0].data(), v.size() * 3}; }

std::vector<Vec3> vec3s(const std::vector<double>& flat_values) {
  std::vector<Vec3> v(flat_values.size() / 3);
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = Vec3(flat_values[3 * k], flat_values[3 * k + 1], flat_values[3 * k + 2]);
  return v;
}

void write_table(h5::Group g, const ContactTable& t) {
  const std::size_t n = t.size();
  g.write("key_i", std::span<const std::int64_t>(t.key_i), {n});
  g.write("key_j", std::span<const std::int64_t>(t.key_j), {n});
  // Straight from the columns (int8 shifts, uint8 flags; the reader widens them): a widened
  // copy was 16 bytes per pair, the peak of a large run's memory when it wrote its checkpoint.
  static_assert(sizeof(t.shift[0]) == 3, "shift rows are three contiguous int8");
  g.write("shift", std::span<const std::int8_t>(n ? t.shift[0].data() : nullptr, 3 * n), {n, 3});
  g.write("was_active", std::span<const std::uint8_t>(t.was_active), {n});
  h5::Group st = g.group("state");
  for (auto& col : t.states()) {
    st.write(col.name, std::span<const double>(col.values), {n});
    st.set_dataset_attr(col.name, "initial", fmt::format("{:.17g}", col.initial));
  }
}

void read_table(h5::Group g, ContactTable& t, const ParticleStore& p, const std::string& file) {
  const auto ki = g.read_int64("key_i"), kj = g.read_int64("key_j");
  const auto shift = g.read_int64("shift"), was = g.read_int64("was_active");
  std::vector<PairCandidate> cands;
  for (std::size_t c = 0; c < ki.size(); ++c) {
    const Index li = p.local(ki[c]);
    const Index lj = t.walls() ? Index(kj[c]) : p.local(kj[c]);
    if (li < 0 || lj < 0) throw UsageError(file + ": checkpoint contact refers to a particle that is not in it");
    cands.push_back({li, lj, {std::int8_t(shift[3 * c]), std::int8_t(shift[3 * c + 1]), std::int8_t(shift[3 * c + 2])}});
  }
  h5::Group st = g.open_group("state");
  std::vector<std::pair<int, std::vector<double>>> cols;
  for (auto& name : st.children()) {
    const double initial = std::stod(st.dataset_attr_string(name, "initial"));
    cols.emplace_back(t.register_state(name, initial), st.read_double(name));
  }
  t.rebuild(cands, p);
  // rebuild() sorted the entries: place each saved row by its key.
  std::map<std::pair<GlobalId, GlobalId>, std::size_t> row;
  for (std::size_t c = 0; c < ki.size(); ++c) row[{ki[c], kj[c]}] = c;
  for (std::size_t c = 0; c < t.size(); ++c) {
    const std::size_t r = row.at({t.key_i[c], t.key_j[c]});
    t.was_active[c] = static_cast<std::uint8_t>(was[r]);
    for (auto& [slot, values] : cols) t.state(slot)[c] = values[r];
  }
}

void read_walls(h5::Group g, Domain& d, const std::string& file) {
  const auto point = vec3s(g.read_double("point")), normal = vec3s(g.read_double("normal"));
  const auto velocity = vec3s(g.read_double("velocity")), force = vec3s(g.read_double("force"));
  const auto area = g.read_double("area");
  std::vector<std::int64_t> frictionless(point.size(), 1);
  if (g.exists("frictionless")) frictionless = g.read_int64("frictionless");
  std::vector<std::string> names;
  std::stringstream ss(g.attr_string("names"));
  for (std::string nm; std::getline(ss, nm, ',');) names.push_back(nm);
  if (!d.walls.empty() && d.walls.size() != point.size())
    throw UsageError(fmt::format("{}: it holds {} walls but the scene makes {}", file, point.size(), d.walls.size()));
  d.walls.resize(point.size());
  for (std::size_t k = 0; k < point.size(); ++k) {
    Wall& w = d.walls[k];
    if (k < names.size()) w.name = names[k];
    w.point = point[k];
    w.normal = normal[k];
    w.velocity = velocity[k];
    w.force = force[k];
    w.area = area[k];
    w.frictionless = frictionless[k] != 0;
  }
}

Box parse_box(const std::string& text) {
  std::istringstream ss(text);
  Box b;
  ss >> b.lo[0] >> b.lo[1] >> b.lo[2] >> b.hi[0] >> b.hi[1] >> b.hi[2];
  return b;
}

void read_particles(h5::Group pg, ParticleStore& p, bool full_state) {
  const auto id = pg.read_int64("id");
  const auto pos = vec3s(pg.read_double("position")), vel = vec3s(pg.read_double("velocity"));
  const auto radius = pg.read_double("radius");
  const auto material = pg.read_int64("material");
  std::vector<Vec3> ang(id.size(), Vec3::Zero());
  if (pg.exists("angular_velocity")) ang = vec3s(pg.read_double("angular_velocity"));
  const std::size_t n = id.size();
  p = ParticleStore{};
  p.id.assign(id.begin(), id.end());
  p.position = pos;
  p.velocity = vel;
  p.angular_velocity = ang;
  p.radius = radius;
  p.material.assign(material.begin(), material.end());
  p.force.assign(n, Vec3::Zero());
  p.torque.assign(n, Vec3::Zero());
  p.flags.assign(n, 0);
  p.mass.assign(n, 0.0);
  p.inertia.assign(n, 0.0);
  if (full_state) {
    p.force = vec3s(pg.read_double("force"));
    p.torque = vec3s(pg.read_double("torque"));
    p.mass = pg.read_double("mass");
    p.inertia = pg.read_double("inertia");
    const auto fl = pg.read_int64("flags");
    for (std::size_t k = 0; k < n; ++k) p.flags[k] = static_cast<std::uint8_t>(fl[k]);
  }
  p.owned_count = n;
  GlobalId next = 0;
  for (auto g : id) next = std::max<GlobalId>(next, g + 1);
  p.set_next_id(next);
  p.rebuild_id_map();
  if (pg.exists("field"))
    for (auto& name : pg.open_group("field").children()) {
      h5::Dims dims;
      auto values = pg.open_group("field").read_double(name, &dims);
      const int comps = dims.size() > 1 ? static_cast<int>(dims[1]) : 1;
      const int slot = p.register_field(name, comps);
      std::copy(values.begin(), values.end(), p.field(slot).begin());
    }
}

}  // namespace

void Simulation::write_checkpoint(const std::string& path) {
  // Results first: the file on disk then holds every row up to the checkpoint, so a resume after
  // a SIGKILL continues it without a gap.
  if (results_) {
    results_->flush();
    last_flush_ = std::chrono::steady_clock::now();
  }
  const std::string tmp = path + ".tmp";
  {
    h5::File f = h5::File::create(tmp);
    h5::Group root = f.root();
    h5::Group c = root.group("checkpoint");
    c.set_attr("granframe_version", std::string(GRANFRAME_VERSION));
    c.set_attr("scene_yaml", scene_.text_as_run);
    c.set_attr("step", static_cast<std::int64_t>(ctx_->step));
    c.set_attr("time", ctx_->time);
    c.set_attr("stage_index", static_cast<std::int64_t>(stage_.index));
    c.set_attr("stage_start_time", stage_.start_time);
    c.set_attr("stage_start_step", static_cast<std::int64_t>(stage_.start_step));
    c.set_attr("stage_started", static_cast<std::int64_t>(stage_started_));
    std::ostringstream rng;
    rng << rng_;
    c.set_attr("rng", rng.str());
    const Box& b = domain_.box;
    c.set_attr("box", fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}", b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.hi[2]));

    const auto& p = particles_;
    const std::size_t n = p.size();
    h5::Group pg = root.group("particles");
    pg.write("id", std::span<const std::int64_t>(p.id), {n});
    pg.write("position", flat(p.position), {n, 3});
    pg.write("velocity", flat(p.velocity), {n, 3});
    pg.write("angular_velocity", flat(p.angular_velocity), {n, 3});
    pg.write("force", flat(p.force), {n, 3});
    pg.write("torque", flat(p.torque), {n, 3});
    pg.write("radius", std::span<const double>(p.radius), {n});
    pg.write("mass", std::span<const double>(p.mass), {n});
    pg.write("inertia", std::span<const double>(p.inertia), {n});
    pg.write("material", std::span<const std::int32_t>(p.material), {n});
    std::vector<std::int32_t> flags(p.flags.begin(), p.flags.end());
    pg.write("flags", std::span<const std::int32_t>(flags), {n});
    for (auto& fld : p.fields()) {
      const std::size_t k = static_cast<std::size_t>(fld.components);
      pg.write("field/" + fld.name, std::span<const double>(fld.values), k == 1 ? h5::Dims{n} : h5::Dims{n, k});
    }
    write_table(root.group("contacts/pairs"), pairs_);
    write_table(root.group("contacts/walls"), wall_contacts_);
    write_walls(root.group("walls"), domain_);
    h5::Group comp = root.group("components");
    for (std::size_t k = 0; k < owned_.size(); ++k) {
      const auto state = owned_[k]->save_state();
      const std::string name = fmt::format("{:03d}", k);
      comp.write(name, std::span<const double>(state), {state.size()});
      comp.set_dataset_attr(name, "type", owned_[k]->type());
    }
    std::vector<double> next_times;
    for (auto& o : observers_) next_times.push_back(o.trigger.next_time());
    root.write("observer_next_time", std::span<const double>(next_times), {next_times.size()});
    f.close();
  }
  std::filesystem::rename(tmp, path);
  log_->debug("checkpoint written: {} (step {})", path, ctx_->step);
}

void Simulation::load_checkpoint_particles(const std::string& path) {
  h5::File f;
  try {
    f = h5::File::open(path, false);
  } catch (const std::exception& e) {
    throw UsageError("--resume " + path + ": not a readable checkpoint (" + e.what() + ")");
  }
  h5::Group root = f.root();
  if (!root.exists("checkpoint") || !root.exists("particles"))
    throw UsageError("--resume " + path + ": not a granframe checkpoint (no /checkpoint group)");
  read_particles(root.open_group("particles"), particles_, true);
  h5::Group c = root.open_group("checkpoint");
  domain_.box = parse_box(c.attr_string("box"));
  ctx_->step = c.attr_int64("step");
  ctx_->time = c.attr_double("time");
  resume_stage_ = static_cast<std::size_t>(c.attr_int64("stage_index"));
  if (resume_stage_ >= scene_.stages.size())
    throw UsageError(fmt::format("--resume {}: the checkpoint is in stage {} but the scene has {} stages", path,
                                 resume_stage_, scene_.stages.size()));
  stage_.index = static_cast<int>(resume_stage_);
  stage_.name = scene_.stages[resume_stage_].name;
  stage_.start_time = c.attr_double("stage_start_time");
  stage_.start_step = c.attr_int64("stage_start_step");
  resume_stage_started_ = c.attr_int64("stage_started") != 0;
  std::istringstream rng(c.attr_string("rng"));
  rng >> rng_;
  resumed_ = true;
}

void Simulation::load_checkpoint_state(const std::string& path) {
  h5::File f = h5::File::open(path, false);
  h5::Group root = f.root();
  read_walls(root.open_group("walls"), domain_, path);
  // Tables are restored after setup(), so the laws' state columns exist and keep their initials.
  read_table(root.open_group("contacts/pairs"), pairs_, particles_, path);
  read_table(root.open_group("contacts/walls"), wall_contacts_, particles_, path);
  h5::Group comp = root.open_group("components");
  const auto names = comp.children();
  // A scene may append stages after the checkpoint's: their stop conditions are the last
  // components and start fresh. Every other component must match the checkpoint's, in order.
  std::size_t fresh_from = owned_.size();
  for (std::size_t s = conditions_.size(); s-- > resume_stage_ + 1;) {
    if (!conditions_[s]) continue;
    if (fresh_from == 0 || owned_[fresh_from - 1].get() != conditions_[s]) break;
    --fresh_from;
  }
  if (names.size() > owned_.size() || names.size() < fresh_from)
    throw UsageError(fmt::format("--resume {}: the checkpoint has {} components, the scene {}: resume with the scene that "
                                 "wrote it (or one that only adds stages after the checkpoint's stage)",
                                 path, names.size(), owned_.size()));
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string name = fmt::format("{:03d}", k);
    const std::string type = comp.dataset_attr_string(name, "type");
    if (type != owned_[k]->type())
      throw UsageError(fmt::format("--resume {}: component {} is '{}' in the checkpoint but '{}' in the scene", path, k, type, owned_[k]->type()));
    const auto state = comp.read_double(name);
    owned_[k]->load_state(state);
  }
  const auto next_times = root.read_double("observer_next_time");
  for (std::size_t k = 0; k < observers_.size() && k < next_times.size(); ++k) observers_[k].trigger.set_next_time(next_times[k]);
  log_->info("resumed from {} at step {} (t = {:g} s), stage '{}'", path, ctx_->step, ctx_->time, stage_.name);
}

void Simulation::open_results_for_resume() {
  const std::string path = output_dir() + "/results.h5";
  // A live file left by a killed run is the newest state; then the last closed file.
  for (const std::string& from : {Results::live_path_for(path), path}) {
    if (!std::filesystem::exists(from)) continue;
    try {
      results_ = std::make_unique<Results>(path, ctx_->step, from);
      if (from != path) log_->info("continuing {}, left by an interrupted run", from);
      return;
    } catch (const std::exception& e) {
      log_->warn("{} cannot be continued ({})", from, e.what());
    }
  }
  log_->warn("writing a new results file {}", path);
  results_ = std::make_unique<Results>(path);
}

// ---------------------------------------------------------------------------------------
void Simulation::build_from_snapshot(h5::Group& snap) {
  make_components();
  read_particles(snap.open_group("particles"), particles_, false);
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const int m = particles_.material[i];
    if (m < 0 || m >= static_cast<int>(scene_.materials.size()))
      throw UsageError(fmt::format("snapshot particle {} has material index {} but the scene has {} materials", particles_.id[i], m, scene_.materials.size()));
    const double r = particles_.radius[i], rho = scene_.materials[m].density;
    particles_.mass[i] = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    particles_.inertia[i] = 0.4 * particles_.mass[i] * r * r;
  }
  if (snap.has_attr("box")) domain_.box = parse_box(snap.attr_string("box"));
  else default_box();
  ctx_->step = snap.attr_int64("step");
  ctx_->time = snap.attr_double("time");
  for (auto& c : owned_) c->setup(*ctx_);
  if (snap.exists("walls")) read_walls(snap.open_group("walls"), domain_, "snapshot");

  // Contacts: the saved ones interacted; rebuild both tables from them with their forces.
  h5::Group cg = snap.open_group("contacts");
  const auto ci = cg.read_int64("i"), cj = cg.read_int64("j");
  const auto fn = cg.read_double("normal_force"), gap = cg.read_double("gap");
  std::vector<double> fc(ci.size(), 0.0), vol(ci.size(), 0.0);
  if (cg.exists("normal_force_cohesive")) fc = cg.read_double("normal_force_cohesive");
  if (cg.exists("bridge_volume")) vol = cg.read_double("bridge_volume");
  const auto ft = vec3s(cg.read_double("tangential_force"));
  std::vector<Vec3> normal;
  if (cg.exists("normal")) normal = vec3s(cg.read_double("normal"));
  else normal = vec3s(cg.read_double("branch_i"));  // along n; normalised below
  std::vector<PairCandidate> pc, wc;
  for (std::size_t c = 0; c < ci.size(); ++c) {
    const Index li = particles_.local(ci[c]);
    if (cj[c] < 0) wc.push_back({li, Index(-cj[c] - 1), {0, 0, 0}});
    else pc.push_back({li, particles_.local(cj[c]), {0, 0, 0}});
  }
  const int vp = pairs_.register_state("bridge_volume"), vw = wall_contacts_.register_state("bridge_volume");
  pairs_.rebuild(pc, particles_);
  wall_contacts_.rebuild(wc, particles_);
  pairs_.begin_step();
  wall_contacts_.begin_step();
  std::map<std::pair<GlobalId, GlobalId>, std::size_t> pair_row, wall_row;
  for (std::size_t c = 0; c < pairs_.size(); ++c) pair_row[{pairs_.key_i[c], pairs_.key_j[c]}] = c;
  for (std::size_t c = 0; c < wall_contacts_.size(); ++c) wall_row[{wall_contacts_.key_i[c], wall_contacts_.key_j[c]}] = c;
  for (std::size_t r = 0; r < ci.size(); ++r) {
    const bool wall = cj[r] < 0;
    ContactTable& t = wall ? wall_contacts_ : pairs_;
    GlobalId a = ci[r], b = wall ? -cj[r] - 1 : cj[r];
    Vec3 n = normal[r].normalized();
    Vec3 f_t = ft[r];
    if (!wall && a > b) {  // the table keys pairs by the smaller id: the force is on the other one
      std::swap(a, b);
      n = -n;
      f_t = -f_t;
    }
    const std::size_t c = (wall ? wall_row : pair_row).at({a, b});
    t.gap[c] = gap[r];
    t.normal[c] = n;
    t.fn_cohesion[c] = fc[r];
    t.fn_contact[c] = fn[r] - fc[r];
    t.ft[c] = f_t;
    t.active[c] = 1;
    t.was_active[c] = 1;
    t.state(wall ? vw : vp)[c] = vol[r];
  }
  built_ = true;
}

void Simulation::analyze(Results& results, const std::vector<std::string>& names) {
  for (auto& s : observers_) {
    if (!names.empty() && std::find(names.begin(), names.end(), s.spec->name) == names.end() &&
        std::find(names.begin(), names.end(), s.spec->type) == names.end())
      continue;
    auto out = results.observer_output(s.spec->name, ctx_->step);
    s.observer->observe(*ctx_, *out);
  }
}

}  // namespace granframe
