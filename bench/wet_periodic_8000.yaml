# Wet benchmark: the dry peer scene plus the paper's capillary law and liquid (w = 0.007, bridges
# in every gap within the debonding distance, distributed at the start): granframe only (the
# peer kit has no capillary law), compared with dry_periodic_8000.yaml in the same session.
granframe: 1
name: bench-wet-8000
materials: {glass: {density: 2700}}
domain:
  box: [[-1.4999053947708700e-02, -1.4999053947708700e-02, -1.4999053947708700e-02],
        [1.4999053947708700e-02, 1.4999053947708700e-02, 1.4999053947708700e-02]]
  periodic: true
neighbour: {skin: 1.0e-4}
particles:
  - {file: packing8000.txt, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: damping/normal_viscous, alpha_n: 0.8}
  - {type: capillary/richefeu, kappa: 0.4, contact_angle: 0, lambda_c: 0.9}
  - {type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}
liquid: {type: liquid/homogeneous, water_content: 0.007, density: 1000}
run: {steps: 2000}
output: {series_every: 1000}
