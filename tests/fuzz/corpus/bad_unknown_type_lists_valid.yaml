# expect: valid types: 
# also: elastic/linear (contact)
# absent: snapshot (
# absent: bonds (
granframe: 1
materials: {glass: {density: 2700}}
particles:
  - add: {position: [0, 0, 0], radius: 0.0005}
  - add: {position: [0.0011, 0, 0], radius: 0.0005}
integrator: {type: velocity_verlet, dt: 1.0e-6}
interactions:
  - {type: spring/hertz, kn: 1000}
run: {time: 0.001}
