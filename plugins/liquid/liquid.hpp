// The liquid plugin's components (private to this plugin): the homogeneous water distribution
// with bridge rupture / formation bookkeeping, and the observer of the liquid budget.
#pragma once
#include <granframe/plugin.hpp>

#include <cstdint>
#include <vector>

namespace granframe::liquid {

// The shared names (docs/laws.md): the contact column both the capillary laws and the liquid
// read, and the particle field holding the liquid a sphere carries outside any bridge.
inline constexpr const char* kBridgeVolume = "bridge_volume";
inline constexpr const char* kFilmVolume = "film_volume";

struct Budget {
  double bridges = 0, films = 0;
  std::int64_t n_bridges = 0;
  double total() const { return bridges + films; }
};
Budget measure(const Context& ctx);

class Homogeneous final : public Component {
 public:
  static void declare(Declaration& d);
  void configure(const Params& p) override;
  void setup(Context& ctx) override;
  PhaseMask phases() const override;
  void run(Phase phase, Context& ctx) override;
  std::vector<std::string> actions() const override { return {"distribute"}; }
  void action(const std::string& name, Context& ctx) override;
  void series(Context& ctx, SeriesSink& sink) override;
  std::vector<double> save_state() const override;
  void load_state(std::span<const double> state) override;

 private:
  enum class Split { radius, equal };
  enum class Spread { equal, partner_radius, volume };
  enum class Placement { gaps, films };
  enum class Source { films, films_and_bridges };

  void distribute(Context& ctx);
  void rupture_bridges(Context& ctx);
  void form_bridges(Context& ctx);
  // Gives a bridge to each row of `rows` (touching pairs with no bridge and a bridge law) from
  // its spheres' liquid by the new_bridge_source rule (docs/laws.md); returns how many formed
  // (a row between two spheres without liquid stays dry) and lists in wetted_ the spheres that
  // held no liquid before and hold a bridge now.
  std::size_t form_on(Context& ctx, std::span<const std::size_t> rows);
  // Lists in spread_rows_, in table order, the rows naming a sphere of touched_; their count.
  std::size_t rows_naming_touched(const ContactTable& t);
  // Sphere i's part of the liquid of a bridge between i and j, as a rupture would split it.
  double share_of_i(Index i, Index j, std::span<const double> radius) const {
    return split_ == Split::radius ? radius[i] / (radius[i] + radius[j]) : 0.5;
  }
  void check_budget(const Context& ctx);
  // The bridge law acting between two materials (first in the stack), nullptr if none.
  const Interaction* law_for(int material_i, int material_j) const;
  // The smallest volume whose rupture gap reaches `gap` under `law` (0 for gap <= 0).
  static double volume_reaching(const Interaction& law, double gap, double ri, double rj);
  // An upper bound of the rupture gap of a bridge of `volume` between any two spheres present.
  double rupture_bound(const Context& ctx, double volume) const;

  // parameters
  bool from_water_content_ = true;
  double water_content_ = 0, density_ = 1000, fixed_volume_ = 0;
  bool distribute_at_start_ = true;
  Split split_ = Split::radius;
  Spread spread_ = Spread::equal;
  Placement placement_ = Placement::gaps;
  Source source_ = Source::films_and_bridges;
  std::int64_t check_every_ = 1;

  // state
  double total_water_ = 0;  // m^3: bridges + films, conserved between distributions
  bool distributed_ = false;
  std::int64_t ruptures_ = 0, formations_ = 0;
  // The last conservation check that passed: its step, the pair table's generation and the
  // volume column's version then, its sum of the bridges, and the counters (for the diagnosis).
  std::int64_t checked_step_ = -1, checked_ruptures_ = 0, checked_formations_ = 0;
  std::uint64_t checked_generation_ = 0, checked_version_ = 0;
  double checked_bridges_ = 0;
  int volume_slot_ = -1, film_slot_ = -1;
  std::vector<const Interaction*> bridge_laws_;  // [material_i * n + material_j]
  int n_materials_ = 0;
  double r_min_ = 0, r_max_ = 0;

  // scratch, sized once: no allocation per step
  std::vector<double> pending_, weight_;
  std::vector<int> new_contacts_;
  // per sphere while bridges form (form_on): its bridges, the liquid it holds in them, what it
  // gives each new bridge, and the fraction of its part of each old bridge it draws
  std::vector<int> bridge_count_;
  std::vector<double> held_, give_, draw_;
  std::vector<std::size_t> new_rows_;
  std::vector<Index> wetted_;  // spheres without liquid that the last form_on gave a bridge
  std::vector<Index> touched_;
  std::vector<std::uint8_t> receives_;   // per sphere: 1 while it has liquid to spread (rupture_bridges)
  std::vector<std::uint32_t> spread_rows_;  // the rows naming such a sphere, table order
};

class LiquidObserver final : public Observer {
 public:
  static void declare(Declaration& d);
  void observe(Context& ctx, ObserverOutput& out) override;
};

}  // namespace granframe::liquid
