# expect: guards.contact_stability
# expect: expected true or false
# at: 10:29
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {steps: 10}
guards: {contact_stability: often}
