# Two 1 mm glass spheres at rest, 20 um apart, held by one 1 nL bridge of the template's law
# capillary/linear_bridge: the attraction kappa R (1 - gap/d) pulls them together
# (test: check_pair.cpp compares the force and the gap with the law and its exact motion).
granframe: 1
name: linear-bridge-pair
seed: 1
materials:
  glass: {density: 2700}
particles:
  - add: {position: [-0.00051, 0, 0], radius: 0.0005, material: glass}
  - add: {position: [0.00051, 0, 0], radius: 0.0005, material: glass}
integrator: {type: velocity_verlet, dt: 1.0e-7}
interactions:
  - {type: elastic/linear, kn: 1000}
  - {type: capillary/linear_bridge, kappa: 0.4, rupture_factor: 1.0}
liquid: {type: liquid/homogeneous, bridge_volume: 1.0e-12}
run: {time: 3.0e-4}
observers:
  - {type: snapshot, every: 1000}
