// The analysis plugin's shared computations (private to this plugin): bond signs, particle
// moment tensors and pressures, signed histograms with exponential fits, same-sign clusters.
// Everything is computed from a Context alone, so `granframe analyze` can rebuild one from a
// snapshot and get the same answers: nothing is remembered between observer firings.
#pragma once
#include <granframe/plugin.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace granframe::analysis {

// --- parameters shared by several observers ------------------------------------------------
enum class ContactPoint { midpoint, radius_weighted };

struct BondSettings {
  bool include_walls = false;  // count particle-wall bonds in k+, k-, z and the force pdf
  double zero_force = 0.0;     // |fn| <= this counts as a zero force (N)
};
enum class BoxSource { walls, particles };
struct StressSettings {
  ContactPoint contact_point = ContactPoint::midpoint;
  BoxSource box_source = BoxSource::walls;
  std::optional<Box> box;  // measurement box given by the scene: overrides box_source
};
struct ScaleSettings {
  std::optional<double> f0;     // N
  std::optional<double> kappa;  // N/m: f0 = kappa * Rmax
};
enum class FitMethod { least_squares, maximum_likelihood };
struct FitSettings {
  FitMethod method = FitMethod::least_squares;
  std::int64_t min_count = 10;  // least squares: bins with fewer samples are left out
  double from = 0.0;            // only |x| >= from enters the fit (in units of the scale)
};

void declare_bond_params(Declaration& d);
void declare_stress_params(Declaration& d);
void declare_scale_params(Declaration& d);  // adds the "not both f0 and kappa" check
void declare_fit_params(Declaration& d, const std::string& scale_name);
BondSettings bond_settings(const Params& p);
StressSettings stress_settings(const Params& p);
ScaleSettings scale_settings(const Params& p);
FitSettings fit_settings(const Params& p);
const char* to_string(ContactPoint c);

// --- bonds -----------------------------------------------------------------------------------
// A bond is an active contact (overlap or bridge); its sign is that of the total normal force
// fn = fn_contact + fn_cohesion (positive compressive).
struct BondStats {
  std::vector<std::int64_t> k_plus, k_minus, k_zero;  // per owned particle
  std::int64_t n_compressive = 0, n_tensile = 0, n_zero = 0;  // bonds, each counted once
  std::int64_t n_particles = 0;
  std::vector<double> normal_forces;  // fn of every non-zero bond counted (N)
};
BondStats bond_stats(const Context& ctx, const BondSettings& s);

// --- scales ------------------------------------------------------------------------------------
struct Scale {
  double f0 = 1.0;       // N
  double p0 = 1.0;       // Pa, f0 / <d>^2
  double mean_diameter = 0.0;
  std::string source;    // how f0 was obtained
};
Scale force_scale(const Context& ctx, const ScaleSettings& s, std::span<const double> normal_forces);

// --- particle stresses -------------------------------------------------------------------------
// The box in which the packing fraction and the mean stress are measured: axis-aligned walls
// bound it where present, the domain box elsewhere (BoxSource::walls); or the bounding box of
// the particle surfaces along non-periodic axes (BoxSource::particles); a box given as a
// parameter overrides both.
Box measurement_box(const Context& ctx, const StressSettings& s);

// Branch vector from particle i's centre to the contact point of contact c (pairs: also j's).
Vec3 branch_i(const ContactTable& t, std::size_t c, const ParticleStore& p, ContactPoint cp);
Vec3 branch_j(const ContactTable& t, std::size_t c, const ParticleStore& p, ContactPoint cp);
// Vector from i's centre to j's centre (the periodic image j interacts with).
Vec3 centre_to_centre(const ContactTable& t, std::size_t c, const ParticleStore& p);

struct StressField {
  std::vector<Mat3> moment;    // M_i = sum_j f^ij (x) r^ij  (N m)
  std::vector<Mat3> stress;    // sigma_i = M_i / V_i, tension positive (Pa)
  std::vector<double> pressure;  // p_i = -tr(sigma_i)/3, compression positive (Pa)
  Box box;
  double volume = 0.0;           // of the measurement box (m^3)
  double packing_fraction = 0.0;
  Mat3 mean_stress = Mat3::Zero();  // sum_i M_i / V, tension positive (Pa)
  double mean_pressure = 0.0;       // -tr(mean_stress)/3 (Pa)
  double mean_particle_pressure = 0.0;  // (1/N) sum_i p_i (Pa)
  Vec3 wall_normal_stress = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  // Pa
};
StressField particle_stresses(const Context& ctx, const StressSettings& s);
// Adds the moment of f_i (the force on i at contact c of t; -f_i on j) to both particles' M.
void add_moment(std::vector<Mat3>& moment, const ContactTable& t, std::size_t c, const Vec3& f_i, const ParticleStore& p,
                ContactPoint cp);
// V_i = pi d_i^3 / (6 nu): the particle's share of the box, solid plus pores (paper eq. 10).
double particle_volume(double radius, double packing_fraction);

// --- histograms and fits -------------------------------------------------------------------------
// Bins of equal width with an edge at 0, so that negative and positive values never share a
// bin; bin k covers [k w, (k+1) w). density integrates to 1 over all bins.
struct Histogram {
  double width = 0.0;
  std::int64_t first_bin = 0;  // index k of the first bin
  std::vector<double> centers, density;
  std::vector<std::int64_t> counts;
  std::int64_t total = 0;
  std::int64_t non_finite = 0;  // values left out (inf or NaN): binning them is undefined
};
Histogram signed_histogram(std::span<const double> values, double width);

struct ExponentialFit {
  double rate = std::numeric_limits<double>::quiet_NaN();   // alpha in P ~ exp(-alpha |x|)
  double error = std::numeric_limits<double>::quiet_NaN();  // one standard deviation
  std::int64_t used = 0;  // bins (least squares) or samples (maximum likelihood) used
};
enum class Side { negative, positive };
ExponentialFit fit_exponential(const Histogram& h, std::span<const double> values, Side side, const FitSettings& s);

// Writes bin_centers, density, counts and, for each side, decay_rate_<side>, its _error and
// fit_used_<side>, plus largest_<side> (signed, in units of the scale). `scaled` = values / scale.
struct SideNames {
  std::string negative, positive;  // "tensile", "compressive" or "negative", "positive"
  std::string scale;               // "f0" or "p0"
};
void write_signed_pdf(ObserverOutput& out, std::span<const double> scaled, double width, const FitSettings& fit,
                      const SideNames& names);

// --- clusters of same-sign particles -----------------------------------------------------------
struct Clusters {
  std::vector<std::int64_t> label;  // per particle: cluster index (sizes descending), -1 if not in the phase
  std::vector<std::int64_t> sizes;  // descending
  std::vector<std::array<std::int64_t, 3>> spans;  // per cluster: spans along x, y, z (0/1)
};
// Particles with sign(pressure) == phase_sign, connected through active particle-particle
// bonds whose both ends are in the phase.
Clusters phase_clusters(const Context& ctx, std::span<const double> pressure, int phase_sign, const Box& box,
                        double span_margin);

// --- writing -------------------------------------------------------------------------------------
void put(ObserverOutput& out, const std::string& name, const std::vector<double>& v, const std::string& unit,
         const std::string& doc, std::vector<std::size_t> dims = {});
void put(ObserverOutput& out, const std::string& name, const std::vector<std::int64_t>& v, const std::string& unit,
         const std::string& doc, std::vector<std::size_t> dims = {});
void put_count(ObserverOutput& out, const std::string& name, std::int64_t v, const std::string& doc);
// Attributes every analysis group carries: observer_type, step, time.
void tag(ObserverOutput& out, const Context& ctx, const std::string& type);
std::vector<double> flatten(const std::vector<Mat3>& m);  // N x 3 x 3, row-major
std::vector<double> flatten(const Mat3& m);

}  // namespace granframe::analysis
