// liquid/homogeneous: the water of a gravimetric content spread in equal bridges over every pair
// within the debonding gap (a fixed point, since the gap depends on the volume) or put on the
// spheres as films, then moved by rupture and contact events so that bridges + films stay equal
// to the total, which it checks (docs/laws.md).
#include "liquid.hpp"

#include <granframe/detail/neighbour.hpp>
#include <granframe/simd.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace granframe::liquid {

Budget measure(const Context& ctx) {
  Budget b;
  if (int s = ctx.pairs.find_state(kBridgeVolume); s >= 0)
    for (double v : std::as_const(ctx.pairs).state(s))
      if (v > 0) {
        b.bridges += v;
        ++b.n_bridges;
      }
  if (int f = ctx.particles.find_field(kFilmVolume); f >= 0)
    for (double v : ctx.particles.field(f).first(ctx.particles.owned())) b.films += v;
  return b;
}

void Homogeneous::declare(Declaration& d) {
  d.summary("Homogeneous liquid: total water Vw = w sum(m_s)/rho_w spread in equal bridges over every pair whose "
            "gap is within the debonding gap of that volume (fixed point Vb = Vw / Nb(delta_max(Vb))), or put "
            "on the spheres as films; on rupture the bridge's liquid goes to its two spheres and on to their "
            "other bridges, or stays on a sphere as a film; a new contact between spheres holding liquid forms "
            "a bridge from their films and, where those are short, their other bridges; bridges + films = Vw "
            "is checked.")
      .reference("Richefeu, Radjai, El Youssoufi, Eur. Phys. J. E 21 (2006) 359, sec. 2; Richefeu, El Youssoufi, "
                 "Radjai, Phys. Rev. E 73 (2006) 051304");
  d.real("water_content").unit("-").optional().non_negative().doc(
      "gravimetric water content w (mass of water / mass of solid); give it or bridge_volume");
  d.real("density").unit("kg/m^3").def(1000.0).positive().doc("liquid density rho_w");
  d.real("bridge_volume").unit("m^3").optional().positive().doc(
      "give every bond this volume instead of solving it from water_content (bonds: pairs within its "
      "debonding gap)");
  d.choice("distribute_at", {"start", "action"})
      .def(std::string("start"))
      .doc("start: the water is distributed once, on the packing as built, before the first step; action: only "
           "when a stage runs liquid.distribute (dry preparation first)");
  d.choice("initial_placement", {"gaps", "films"})
      .def(std::string("gaps"))
      .doc("where the distribution puts the water: gaps: equal bridges in every pair within the debonding gap "
           "(the fixed point, the paper); films: on each sphere, w m_i/rho_w (needs water_content), no bridge but "
           "on the pairs touching then, bridges forming as contacts form (a packing assembled from a wet gas)");
  d.choice("new_bridge_source", {"films_and_bridges", "films"})
      .def(std::string("films_and_bridges"))
      .doc("where a new contact's bridge takes its liquid: films_and_bridges: each sphere gives it what it would "
           "give each of its bridges with its liquid spread equally over them and the new one, from its film "
           "first, then from its other bridges in proportion to its part of each (every contact of spheres "
           "holding liquid is wet); films: the spheres' whole films only (none: the contact stays dry)");
  d.integer("check_every")
      .unit("steps")
      .min(1)
      .def(std::int64_t(1))
      .doc("steps between checks that bridges + films = Vw to 1e-10 Vw (the run stops with a diagnosis, exit "
           "status 3, otherwise)");
  d.choice("rupture_split", {"radius", "equal"})
      .def(std::string("radius"))
      .doc("how a ruptured bridge's liquid is split between its two spheres: in proportion to their radii "
           "(the paper) or in halves");
  d.choice("rupture_spread", {"equal", "partner_radius", "volume"})
      .def(std::string("equal"))
      .doc("how a sphere spreads its share over its remaining bridges: equally, in proportion to the partner's "
           "radius, or to the bridges' current volumes; with no bridge left it keeps the share as a film");
  d.validate = [](const Params& p) {
    std::vector<std::string> e;
    if (p.has("water_content") == p.has("bridge_volume"))
      e.push_back(p.has("water_content") ? "give water_content or bridge_volume, not both"
                                         : "give the amount of liquid: water_content (-) or bridge_volume (m^3)");
    else if (p.has("bridge_volume") && p.string("initial_placement") == "films")
      e.push_back("initial_placement: films needs water_content: bridge_volume is a volume per bond, and films "
                  "make no bonds");
    return e;
  };
}

void Homogeneous::configure(const Params& p) {
  from_water_content_ = p.has("water_content");
  water_content_ = from_water_content_ ? p.real("water_content") : 0.0;
  fixed_volume_ = p.has("bridge_volume") ? p.real("bridge_volume") : 0.0;
  density_ = p.real("density");
  distribute_at_start_ = p.string("distribute_at") == "start";
  const std::string& split = p.string("rupture_split");
  split_ = split == "equal" ? Split::equal : Split::radius;
  const std::string& spread = p.string("rupture_spread");
  spread_ = spread == "partner_radius" ? Spread::partner_radius : spread == "volume" ? Spread::volume : Spread::equal;
  placement_ = p.string("initial_placement") == "films" ? Placement::films : Placement::gaps;
  source_ = p.string("new_bridge_source") == "films" ? Source::films : Source::films_and_bridges;
  check_every_ = p.integer("check_every");
}

void Homogeneous::setup(Context& ctx) {
  // Particles that arrive with a film field come from a checkpoint (or a snapshot): they are
  // wet already, and their films must survive; the kernel restores the bridges after setup.
  const bool particles_carry_liquid = ctx.particles.find_field(kFilmVolume) >= 0;
  volume_slot_ = ctx.pairs.register_state(kBridgeVolume, 0.0);
  film_slot_ = ctx.particles.register_field(kFilmVolume, 1, 0.0);
  n_materials_ = static_cast<int>(ctx.materials.size());
  bridge_laws_.assign(static_cast<std::size_t>(n_materials_ * n_materials_), nullptr);
  bool any = false;
  for (const Interaction* law : ctx.interactions) {
    if (law->bridge_rupture_distance(1e-12, 1e-3, 1e-3) < 0) continue;  // not a bridge law
    any = true;
    for (int a = 0; a < n_materials_; ++a)
      for (int b = 0; b < n_materials_; ++b) {
        const auto k = static_cast<std::size_t>(a * n_materials_ + b);
        if (!bridge_laws_[k] && (law->material_filter.empty() || law->material_filter[k])) bridge_laws_[k] = law;
      }
  }
  if (!any)
    throw UsageError(fmt::format("{}: no capillary law in interactions: holds the bridges; add one, e.g. "
                                 "{{type: capillary/richefeu, kappa: 0.4}}", type()));
  const auto& p = ctx.particles;
  r_min_ = std::numeric_limits<double>::infinity();
  r_max_ = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    r_min_ = std::min(r_min_, p.radius[i]);
    r_max_ = std::max(r_max_, p.radius[i]);
  }
  pending_.assign(p.size(), 0.0);
  weight_.assign(p.size(), 0.0);
  new_contacts_.assign(p.size(), 0);
  bridge_count_.assign(p.size(), 0);
  held_.assign(p.size(), 0.0);
  give_.assign(p.size(), 0.0);
  draw_.assign(p.size(), 0.0);
  receives_.assign(p.size(), 0);
  touched_.reserve(p.size());
  if (distribute_at_start_ && !particles_carry_liquid) distribute(ctx);
}

PhaseMask Homogeneous::phases() const { return phase_bit(Phase::contact_events) | phase_bit(Phase::post_step); }

void Homogeneous::run(Phase phase, Context& ctx) {
  if (!distributed_) return;
  if (phase == Phase::contact_events) {
    rupture_bridges(ctx);
    form_bridges(ctx);
  } else if (phase == Phase::post_step && (ctx.step + 1) % check_every_ == 0) {  // after steps N, 2N, ...
    check_budget(ctx);
  }
}

void Homogeneous::action(const std::string& name, Context& ctx) {
  if (name != "distribute") return;
  if (distributed_ && distribute_at_start_)
    ctx.log.warn("{}: liquid.distribute runs again although the water was already distributed at the start "
                 "(distribute_at: start): the stages before this one ran wet; set distribute_at: action for a dry "
                 "preparation", type());
  distribute(ctx);
}

const Interaction* Homogeneous::law_for(int material_i, int material_j) const {
  return bridge_laws_[static_cast<std::size_t>(material_i * n_materials_ + material_j)];
}

double Homogeneous::volume_reaching(const Interaction& law, double gap, double ri, double rj) {
  if (gap <= 0) return 0.0;
  // The rupture gap grows with the volume: bracket, then bisect on a log scale.
  double hi = gap * gap * gap;
  for (int k = 0; law.bridge_rupture_distance(hi, ri, rj) < gap; ++k, hi *= 8)
    if (k == 100) return std::numeric_limits<double>::infinity();  // no volume reaches it
  double lo = hi;
  for (int k = 0; k < 100 && law.bridge_rupture_distance(lo, ri, rj) >= gap; ++k) lo /= 8;
  for (int k = 0; k < 200 && hi > lo * (1 + 1e-14); ++k) {
    const double mid = std::sqrt(lo * hi);
    (law.bridge_rupture_distance(mid, ri, rj) >= gap ? hi : lo) = mid;
  }
  return hi;
}

double Homogeneous::rupture_bound(const Context& ctx, double volume) const {
  // Assumes, as both capillary laws satisfy, that the rupture gap is monotone in each radius.
  double bound = 0;
  for (const Interaction* law : bridge_laws_) {
    if (!law) continue;
    for (auto [a, b] : {std::pair{r_min_, r_min_}, std::pair{r_min_, r_max_}, std::pair{r_max_, r_max_}})
      bound = std::max(bound, law->bridge_rupture_distance(volume, a, b));
  }
  return bound;
}

void Homogeneous::distribute(Context& ctx) {
  auto& p = ctx.particles;
  ContactTable& t = ctx.pairs;
  auto volume = t.state(volume_slot_);
  auto film = p.field(film_slot_);
  std::fill(volume.begin(), volume.end(), 0.0);
  std::fill(film.begin(), film.end(), 0.0);
  const std::size_t n = p.owned();
  double solid_mass = 0;
  for (std::size_t i = 0; i < n; ++i) solid_mass += p.mass[i];
  const double water = from_water_content_ ? water_content_ * solid_mass / density_ : 0.0;

  // Candidate pairs come from a search of our own: the contact table only holds pairs within
  // the neighbour skin, and the debonding gap may reach further. The search wants positions
  // inside the periodic box, so it runs on a wrapped copy.
  ParticleStore wrapped = p;
  const Vec3 L = ctx.domain.box.length();
  for (int a = 0; a < 3; ++a)
    if (ctx.domain.periodic[a])
      for (auto& x : wrapped.position) {
        x[a] -= L[a] * std::floor((x[a] - ctx.domain.box.lo[a]) / L[a]);
        if (x[a] >= ctx.domain.box.hi[a]) x[a] -= L[a];
      }
  struct Candidate {
    PairCandidate pair;
    double gap, threshold;  // threshold: smallest volume whose debonding gap reaches this gap
  };
  std::vector<Candidate> candidates;
  std::vector<PairCandidate> found, found_walls;
  NeighbourSearch search;
  search.set_skin(0.0);
  auto collect = [&](double cutoff) {
    search.build(wrapped, ctx.domain, cutoff, found, found_walls);
    candidates.clear();
    for (const auto& pc : found) {
      if (static_cast<std::size_t>(pc.i) >= n || static_cast<std::size_t>(pc.j) >= n) continue;
      const Interaction* law = law_for(p.material[pc.i], p.material[pc.j]);
      if (!law) continue;
      const Vec3 d = wrapped.position[pc.j] + ctx.domain.shift(pc.shift) - wrapped.position[pc.i];
      const double ri = p.radius[pc.i], rj = p.radius[pc.j], gap = d.norm() - ri - rj;
      const double threshold = from_water_content_ ? volume_reaching(*law, gap, ri, rj)
                                                   : (gap <= law->bridge_rupture_distance(fixed_volume_, ri, rj) ? 0.0 : 1.0);
      candidates.push_back({pc, gap, threshold});
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.threshold < b.threshold;
    });
  };

  std::size_t n_bonds = 0;
  double bond_volume = 0;
  if (placement_ == Placement::films) {
    // The bonds here are the pairs in contact now (strict overlap, as the kernel's active flag):
    // they take their bridges from the films below, as new contacts do.
    if (water > 0) collect(0.0);
    n_bonds = candidates.size();
  } else if (!from_water_content_) {
    collect(rupture_bound(ctx, fixed_volume_));
    while (n_bonds < candidates.size() && candidates[n_bonds].threshold == 0.0) ++n_bonds;
    bond_volume = fixed_volume_;
  } else if (water > 0) {
    // Fixed point: the bonds are the N pairs of smallest threshold, with N the largest count for
    // which the N-th pair is still reached by Vw/N. Pairs beyond the search cutoff are never
    // bonds once the debonding gap of Vw/N stays inside it; otherwise widen the search.
    double cutoff = 1.5 * rupture_bound(ctx, water / std::max<double>(1.0, 3.0 * n));
    const double widest = rupture_bound(ctx, water);
    for (;;) {
      collect(cutoff);
      n_bonds = 0;
      for (std::size_t k = 0; k < candidates.size(); ++k)
        if (candidates[k].threshold <= water / double(k + 1)) n_bonds = k + 1;
        else break;
      const double needed = n_bonds > 0 ? rupture_bound(ctx, water / double(n_bonds)) : widest;
      if (needed <= cutoff || cutoff >= widest) break;
      cutoff = std::min(widest, std::max(2.0 * cutoff, needed));
    }
    bond_volume = n_bonds > 0 ? water / double(n_bonds) : 0.0;
  }

  // The bonds must be rows of the contact table: add the missing pairs (state is kept by key).
  auto find_rows = [&](std::vector<std::ptrdiff_t>& rows) {
    std::vector<std::pair<std::pair<GlobalId, GlobalId>, std::size_t>> keys(t.size());
    for (std::size_t c = 0; c < t.size(); ++c) keys[c] = {{t.key_i[c], t.key_j[c]}, c};
    std::sort(keys.begin(), keys.end());
    rows.assign(n_bonds, -1);
    for (std::size_t k = 0; k < n_bonds; ++k) {
      GlobalId a = p.id[candidates[k].pair.i], b = p.id[candidates[k].pair.j];
      if (a > b) std::swap(a, b);
      auto it = std::lower_bound(keys.begin(), keys.end(), std::pair{std::pair{a, b}, std::size_t(0)});
      if (it != keys.end() && it->first == std::pair{a, b}) rows[k] = static_cast<std::ptrdiff_t>(it->second);
    }
  };
  std::vector<std::ptrdiff_t> rows;
  find_rows(rows);
  if (std::find(rows.begin(), rows.end(), -1) != rows.end()) {
    std::vector<PairCandidate> merged;
    merged.reserve(t.size() + n_bonds);
    for (std::size_t c = 0; c < t.size(); ++c) merged.push_back({t.i[c], t.j[c], t.shift[c]});
    for (std::size_t k = 0; k < n_bonds; ++k)
      if (rows[k] < 0) merged.push_back(candidates[k].pair);
    t.rebuild(merged, p);
    find_rows(rows);
  }
  if (placement_ == Placement::films) {
    for (std::size_t i = 0; i < n; ++i) film[i] = water_content_ * p.mass[i] / density_;
    total_water_ = water;
    std::vector<std::size_t> touching(n_bonds);
    for (std::size_t k = 0; k < n_bonds; ++k) touching[k] = static_cast<std::size_t>(rows[k]);
    const std::size_t formed = form_on(ctx, touching);
    const auto formed_volume = std::as_const(t).state(volume_slot_);
    for (std::size_t c : touching) {
      // Interacting from now on, as the gaps placement's bonds (below), so that a bond opening
      // before the capillary law acts still breaks through the event path.
      if (!(formed_volume[c] > 0)) continue;
      t.active[c] = 1;
      t.was_active[c] = 1;
    }
    distributed_ = true;
    ctx.log.info("{}: water {:.4g} m^3 (w = {:g}) placed as films of w m_i/rho_w; {} bridges formed on the pairs "
                 "in contact, the others form as contacts form",
                 type(), total_water_, water_content_, formed);
    return;
  }
  volume = t.state(volume_slot_);
  double gap_reach_min = std::numeric_limits<double>::infinity(), gap_reach_max = 0;
  for (std::size_t k = 0; k < n_bonds; ++k) {
    const auto row = static_cast<std::size_t>(rows[k]);
    volume[row] = bond_volume;
    // A new bridge is an interacting pair from now on: if it opens past its rupture gap before
    // the capillary law ever held it (a bond at the edge of its reach), the kernel must still
    // report it broken so that its liquid comes back, and a rebuild must not drop it.
    t.active[row] = 1;
    t.was_active[row] = 1;
    const auto& pc = candidates[k].pair;
    const double reach = law_for(p.material[pc.i], p.material[pc.j])->bridge_rupture_distance(bond_volume, p.radius[pc.i], p.radius[pc.j]);
    gap_reach_min = std::min(gap_reach_min, reach);
    gap_reach_max = std::max(gap_reach_max, reach);
  }
  total_water_ = from_water_content_ ? water : bond_volume * double(n_bonds);
  if (from_water_content_ && n_bonds == 0 && water > 0) {
    // No pair can hold a bridge (a dilute gas): the water waits on the spheres as films, in
    // proportion to their mass (the water content is gravimetric).
    for (std::size_t i = 0; i < n; ++i) film[i] = water * p.mass[i] / solid_mass;
    ctx.log.warn("{}: no pair is within the debonding gap of even the whole water volume: {:.3g} m^3 kept as films",
                 type(), water);
  }
  distributed_ = true;
  ctx.log.info("{}: water {:.4g} m^3 ({}), {} bridges of {:.4g} m^3, debonding gap {:.4g}{} m, {:.3f} bonds per "
               "particle",
               type(), total_water_,
               from_water_content_ ? fmt::format("w = {:g}", water_content_) : std::string("fixed bridge volume"),
               n_bonds, bond_volume, n_bonds ? gap_reach_min : 0.0,
               n_bonds && gap_reach_max > gap_reach_min * (1 + 1e-12) ? fmt::format(" - {:.4g}", gap_reach_max) : "",
               n ? 2.0 * double(n_bonds) / double(n) : 0.0);
}

void Homogeneous::rupture_bridges(Context& ctx) {
  ContactTable& t = ctx.pairs;
  if (t.broken.empty()) return;
  // The column is taken for writing (ContactTable::state_version, which the capillary law's
  // cached shapes follow) only when a bridge did rupture: most broken contacts are dry.
  const auto seen = std::as_const(t).state(volume_slot_);
  if (std::none_of(t.broken.begin(), t.broken.end(), [&](std::size_t c) { return seen[c] > 0; })) return;
  auto volume = t.state(volume_slot_);
  auto film = ctx.particles.field(film_slot_);
  const auto& radius = ctx.particles.radius;
  touched_.clear();
  auto give = [&](Index i, double share) {
    if (pending_[i] == 0.0) touched_.push_back(i);
    pending_[i] += share;
  };
  for (std::size_t c : t.broken) {
    const double v = volume[c];
    if (!(v > 0)) continue;  // a dry contact that opened
    volume[c] = 0.0;
    ++ruptures_;
    const Index i = t.i[c], j = t.j[c];
    const double share_i = split_ == Split::radius ? v * radius[i] / (radius[i] + radius[j]) : 0.5 * v;
    give(i, share_i);
    give(j, v - share_i);
  }
  if (touched_.empty()) return;
  // Each sphere that received liquid spreads it over its remaining bridges: one pass for the
  // weights, one to add the shares.
  auto weight_of = [&](std::size_t c, Index partner) {
    switch (spread_) {
      case Spread::partner_radius: return radius[partner];
      case Spread::volume: return volume[c];
      case Spread::equal: break;
    }
    return 1.0;
  };
  // Only the rows naming a receiving sphere can change (rows_naming_touched): the rows left out
  // would add nothing, so the sums are the same numbers as over the whole table.
  const std::size_t n_rows = rows_naming_touched(t);
  for (std::size_t k = 0; k < n_rows; ++k) {
    const std::size_t c = spread_rows_[k];
    if (!(volume[c] > 0)) continue;
    const Index i = t.i[c], j = t.j[c];
    if (pending_[i] > 0) weight_[i] += weight_of(c, j);
    if (pending_[j] > 0) weight_[j] += weight_of(c, i);
  }
  for (std::size_t k = 0; k < n_rows; ++k) {
    const std::size_t c = spread_rows_[k];
    if (!(volume[c] > 0)) continue;
    const Index i = t.i[c], j = t.j[c];
    double add = 0;
    if (pending_[i] > 0 && weight_[i] > 0) add += pending_[i] * weight_of(c, j) / weight_[i];
    if (pending_[j] > 0 && weight_[j] > 0) add += pending_[j] * weight_of(c, i) / weight_[j];
    volume[c] += add;
  }
  for (Index i : touched_) {
    if (!(weight_[i] > 0)) film[i] += pending_[i];
    pending_[i] = 0.0;
    weight_[i] = 0.0;
  }
}

std::size_t Homogeneous::rows_naming_touched(const ContactTable& t) {
  // One branch-free pass over the indices: an event touches a few spheres, and two passes over
  // every row per event would cost the liquid more than the rest of its work.
  const std::size_t m = t.size();
  if (receives_.size() != pending_.size()) receives_.assign(pending_.size(), 0);
  for (Index i : touched_) receives_[i] = 1;
  spread_rows_.resize(m);
  std::size_t n_rows = 0;
  {
    const Index* __restrict ti = t.i.data();
    const Index* __restrict tj = t.j.data();
    const std::uint8_t* __restrict receives = receives_.data();
    std::uint32_t* __restrict rows = spread_rows_.data();
    for (std::size_t c = 0; c < m; ++c) {
      rows[n_rows] = static_cast<std::uint32_t>(c);
      n_rows += receives[ti[c]] | receives[tj[c]];
    }
  }
  for (Index i : touched_) receives_[i] = 0;
  return n_rows;
}

void Homogeneous::form_bridges(Context& ctx) {
  ContactTable& t = ctx.pairs;
  if (t.made.empty()) return;
  // A contact made this step with no bridge yet, touching, between wettable materials. Read
  // through a const table: the column is taken for writing only when a bridge forms
  // (ContactTable::state_version).
  const auto volume = std::as_const(t).state(volume_slot_);
  const auto& material = ctx.particles.material;
  auto wants_bridge = [&](std::size_t c) {
    return volume[c] == 0.0 && t.gap[c] <= 0.0 && law_for(material[t.i[c]], material[t.j[c]]) != nullptr;
  };
  new_rows_.clear();
  for (std::size_t c : t.made)
    if (wants_bridge(c)) new_rows_.push_back(c);
  // A dry sphere that takes liquid from a new contact wets its other contacts too, which form in
  // the next round, until no dry sphere is wetted: a contact of a sphere holding liquid is wet.
  while (!new_rows_.empty()) {
    formations_ += static_cast<std::int64_t>(form_on(ctx, new_rows_));
    new_rows_.clear();
    if (wetted_.empty() || source_ == Source::films) break;
    touched_.assign(wetted_.begin(), wetted_.end());
    const std::size_t n_rows = rows_naming_touched(t);
    for (std::size_t k = 0; k < n_rows; ++k)
      if (wants_bridge(spread_rows_[k])) new_rows_.push_back(spread_rows_[k]);
  }
}

std::size_t Homogeneous::form_on(Context& ctx, std::span<const std::size_t> rows) {
  ContactTable& t = ctx.pairs;
  auto film = ctx.particles.field(film_slot_);
  const auto& radius = ctx.particles.radius;
  // k: the sphere's new contacts; n: its bridges; L: its film plus its part of its bridges (what
  // it would hold if they all ruptured). It gives each new bridge g = L / (n + k), the share of
  // one bridge were L spread equally over all n + k, taking k g from its film first and the rest
  // from its bridges, each losing the same fraction of the sphere's part of it. Each bridge of
  // the sphere keeps at least n/(n + k) of that part, so no volume falls to 0 or below.
  touched_.clear();
  for (std::size_t c : rows)
    for (Index s : {t.i[c], t.j[c]})
      if (new_contacts_[s]++ == 0) touched_.push_back(s);
  std::size_t n_rows = 0;
  const auto seen = std::as_const(t).state(volume_slot_);
  if (source_ == Source::films_and_bridges) {
    n_rows = rows_naming_touched(t);
    for (std::size_t k = 0; k < n_rows; ++k) {
      const std::size_t c = spread_rows_[k];
      const double v = seen[c];
      if (!(v > 0)) continue;  // the new rows among them too: they hold nothing yet
      const Index i = t.i[c], j = t.j[c];
      const double part_i = v * share_of_i(i, j, radius);
      if (new_contacts_[i]) {
        ++bridge_count_[i];
        held_[i] += part_i;
      }
      if (new_contacts_[j]) {
        ++bridge_count_[j];
        held_[j] += v - part_i;
      }
    }
  }
  bool any_liquid = false, draws = false;
  for (Index s : touched_) {
    const double liquid = film[s] + held_[s];
    if (!(liquid > 0)) continue;  // a dry sphere gives nothing
    any_liquid = true;
    const int k = new_contacts_[s];
    const double give = liquid / double(bridge_count_[s] + k), from_film = std::min(film[s], k * give);
    give_[s] = give;
    if (held_[s] > 0 && k * give > from_film) {
      draw_[s] = (k * give - from_film) / held_[s];
      draws = true;
    }
    // With no bridge the whole film goes (k g may differ from it by an ulp).
    film[s] = held_[s] > 0 ? film[s] - from_film : 0.0;
  }
  std::size_t formed = 0;
  wetted_.clear();
  if (any_liquid) {
    auto volume = t.state(volume_slot_);
    if (draws)
      for (std::size_t k = 0; k < n_rows; ++k) {
        const std::size_t c = spread_rows_[k];
        const double v = volume[c];
        if (!(v > 0)) continue;
        const Index i = t.i[c], j = t.j[c];
        const double part_i = v * share_of_i(i, j, radius);
        volume[c] = v - (part_i * draw_[i] + (v - part_i) * draw_[j]);
      }
    for (std::size_t c : rows) {
      const double v = give_[t.i[c]] + give_[t.j[c]];
      if (!(v > 0)) continue;
      volume[c] = v;
      ++formed;
      for (Index s : {t.i[c], t.j[c]})
        if (give_[s] == 0.0) wetted_.push_back(s);  // it held no liquid: now it does
    }
    std::sort(wetted_.begin(), wetted_.end());
    wetted_.erase(std::unique(wetted_.begin(), wetted_.end()), wetted_.end());
  }
  for (Index s : touched_) {
    new_contacts_[s] = 0;
    bridge_count_[s] = 0;
    held_[s] = give_[s] = draw_[s] = 0.0;
  }
  return formed;
}

namespace {

// The sum of a column to within ~140 ulps of the sum whatever its length (the values are >= 0):
// eight running sums over blocks of 1024 (128 terms each), the blocks' sums added with
// Neumaier's compensation. A plain running sum over 10^6 bridges could drift by 10^6 ulps.
double column_sum(std::span<const double> x) {
  double result = 0;
  simd::run(simd::level(), [&] {
    constexpr std::size_t kLanes = 8, kRows = 1024;
    const double* __restrict v = x.data();
    const std::size_t n = x.size();
    double sum = 0, compensation = 0;
    for (std::size_t b = 0; b < n; b += kRows) {
      const std::size_t e = std::min(n, b + kRows);
      double lane[kLanes] = {};
      std::size_t c = b;
      for (; c + kLanes <= e; c += kLanes)
        for (std::size_t l = 0; l < kLanes; ++l) lane[l] += v[c + l];
      for (; c < e; ++c) lane[0] += v[c];
      const double block = ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
      const double t = sum + block;
      compensation += std::abs(sum) >= std::abs(block) ? (sum - t) + block : (block - t) + sum;
      sum = t;
    }
    result = sum + compensation;
  });
  return result;
}

}  // namespace

void Homogeneous::check_budget(const Context& ctx) {
  // The bridges are summed again only if someone took their column for writing or the rows
  // changed since the last check (ContactTable::state_version, generation): otherwise their sum
  // is the one checked then, and most steps skip the pass over every row (docs/performance.md,
  // "Output, guards and checks"). The films have no version: summed every time.
  const ContactTable& t = ctx.pairs;
  const bool bridges_unchanged = checked_step_ >= 0 && checked_generation_ == t.generation() &&
                                 checked_version_ == t.state_version(volume_slot_);
  const double bridges = bridges_unchanged ? checked_bridges_ : column_sum(t.state(volume_slot_));
  const double films = column_sum(std::as_const(ctx.particles).field(film_slot_).first(ctx.particles.owned()));
  const double total = bridges + films, error = total - total_water_;
  const std::int64_t step = ctx.step + 1;  // the step ending now, numbered as the guards number it
  // Tolerance 1e-10 Vw: round-off stays far below it (docs/laws.md), and one lost bridge of a
  // million-sphere packing is 2e-7 Vw. Written so that a NaN fails.
  if (std::abs(error) <= 1e-10 * total_water_ || (total_water_ == 0 && total == 0)) {
    checked_step_ = step;
    checked_generation_ = t.generation();
    checked_version_ = t.state_version(volume_slot_);
    checked_bridges_ = bridges;
    checked_ruptures_ = ruptures_;
    checked_formations_ = formations_;
    return;
  }
  const auto volume = std::as_const(ctx.pairs).state(volume_slot_);
  const auto film = std::as_const(ctx.particles).field(film_slot_);
  std::size_t bad_volumes = 0, bad_films = 0;
  for (double v : volume) bad_volumes += !(v >= 0 && v <= std::numeric_limits<double>::max());
  for (double f : film.first(ctx.particles.owned())) bad_films += !(f >= 0 && f <= std::numeric_limits<double>::max());
  throw NumericalError(
      fmt::format("{}: liquid not conserved at step {}: bridges + films = {:.17g} m^3, distributed {:.17g} m^3 "
                  "(relative error {:.3g}, tolerance 1e-10)",
                  type(), step, total, total_water_, total_water_ > 0 ? error / total_water_ : error),
      fmt::format("step {} (t = {:g} s): {}: bridges {:.17g} m^3 + films {:.17g} m^3 = {:.17g} m^3 against the "
                  "{:.17g} m^3 distributed: {:+.3g} m^3; {} bridge volumes and {} films negative or not finite; "
                  "{}; {} ruptures and {} formations since.\nlikely cause: something other than the liquid wrote the "
                  "contact column bridge_volume or the particle field film_volume (a plugin, or a checkpoint or "
                  "snapshot whose liquid does not match the component's saved total); otherwise a bookkeeping "
                  "error of the liquid: please report it with the scene",
                  step, ctx.time + ctx.dt, type(), bridges, films, total, total_water_, error, bad_volumes, bad_films,
                  checked_step_ >= 0 ? fmt::format("the last check passed at step {}", checked_step_)
                                     : std::string("no check passed before"),
                  ruptures_ - checked_ruptures_, formations_ - checked_formations_));
}

void Homogeneous::series(Context& ctx, SeriesSink& sink) {
  const Budget b = measure(ctx);
  sink.put("liquid_total", total_water_);
  sink.put("bridge_volume_sum", b.bridges);
  sink.put("film_volume_sum", b.films);
  sink.put("n_bridges", static_cast<double>(b.n_bridges));
  sink.put("liquid_ruptures", static_cast<double>(ruptures_));
  sink.put("liquid_formations", static_cast<double>(formations_));
}

std::vector<double> Homogeneous::save_state() const {
  return {total_water_, distributed_ ? 1.0 : 0.0, static_cast<double>(ruptures_), static_cast<double>(formations_)};
}

void Homogeneous::load_state(std::span<const double> state) {
  if (state.size() < 4) return;
  total_water_ = state[0];
  distributed_ = state[1] != 0.0;
  ruptures_ = static_cast<std::int64_t>(state[2]);
  formations_ = static_cast<std::int64_t>(state[3]);
}

}  // namespace granframe::liquid
