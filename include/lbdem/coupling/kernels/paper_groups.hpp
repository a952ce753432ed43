// The seed paper's dimensionless groups (physics.md §1.3, §1.6) and its Table 2, so that
// `lbdem check` on a paper deck prints Re, φ and λ in the paper's definitions beside the
// table's values. Pure functions, SI units.
#pragma once
#include <array>
#include <string>

namespace lbdem::coupling {

/// The groups of a deck, under both readings where the paper is ambiguous.
struct PaperGroups {
  double Re_R = 0;       ///< ρ_f R_cyl U / μ, as printed (R_cyl = H/2 in 2D)
  double Re_2R = 0;      ///< ρ_f 2R_cyl U / μ (= ρ_f H U / μ in 2D)
  double lambda = 0;     ///< E*/(ρ_p U²), E* the effective modulus of a particle pair
  double phi_Rstar = 0;  ///< γ/(ρ_p U² R*), R* = r/2 (the symbol list's "effective radius")
  double phi_r = 0;      ///< γ/(ρ_p U² r)
  double beta = 0;       ///< d_p / (2R_cyl)
  double rho_r = 0;      ///< ρ_p/ρ_f
};

/// U: mean inlet velocity (m/s); W: channel height H (2D) or pipe diameter 2R_cyl (3D), m;
/// E_star: pair effective modulus (Pa); gamma: surface energy per surface (J/m²); d: diameter.
inline PaperGroups paper_groups(double rho_f, double mu, double U, double W, double rho_p,
                                double E_star, double gamma, double d) {
  PaperGroups g;
  g.Re_R = rho_f * 0.5 * W * U / mu;
  g.Re_2R = rho_f * W * U / mu;
  const double q = rho_p * U * U;
  g.lambda = E_star / q;
  g.phi_Rstar = gamma / (q * 0.25 * d);
  g.phi_r = gamma / (q * 0.5 * d);
  g.beta = d / W;
  g.rho_r = rho_p / rho_f;
  return g;
}

/// One row of the paper's Table 2 (t_2D, t_3D: dimensionless end times U t / W; 0 = not run).
struct Table2Row {
  const char* name;
  bool two_way;
  double U;  ///< m/s, the Table 1 velocity the row's λ is computed with (physics.md §1.6)
  double Re, phi, lambda, t_2d, t_3d;
};

inline const std::array<Table2Row, 14>& table2() {
  static const std::array<Table2Row, 14> rows{{
      {"A.1", false, 2.9167e-3, 0.75, 15, 2.9387e8, 116, 50},
      {"A.2", false, 2.9167e-3, 0.75, 150, 2.9387e8, 116, 50},
      {"A.3", false, 2.9167e-3, 0.75, 1500, 2.9387e8, 116, 50},
      {"A.4", false, 2.9167e-3, 0.75, 15000, 2.9387e8, 116, 50},
      {"B.1", false, 3.8889e-3, 1.0, 15, 1.65306e8, 155, 0},
      {"B.2", false, 3.8889e-3, 1.0, 150, 1.65306e8, 155, 0},
      {"B.3", false, 3.8889e-3, 1.0, 1500, 1.65306e8, 155, 0},
      {"B.4", false, 3.8889e-3, 1.0, 15000, 1.65306e8, 155, 0},
      {"C.1", false, 5.8333e-3, 1.5, 15, 7.34695e7, 235, 0},
      {"C.2", false, 5.8333e-3, 1.5, 150, 7.34695e7, 235, 0},
      {"C.3", false, 5.8333e-3, 1.5, 1500, 7.34695e7, 235, 0},
      {"C.4", false, 5.8333e-3, 1.5, 15000, 7.34695e7, 235, 0},
      {"D.1", true, 2.9167e-3, 0.75, 15000, 2.9387e8, 0, 50},
      {"D.2", true, 5.8333e-3, 1.5, 15000, 7.34695e7, 0, 50},
  }};
  return rows;
}

/// The row named `name` ("A.4"), or nullptr.
inline const Table2Row* table2_row(const std::string& name) {
  for (const auto& r : table2())
    if (name == r.name) return &r;
  return nullptr;
}

}  // namespace lbdem::coupling
