# expect: missing key 'particles'
granframe: 1
materials: {glass: {density: 2700}}
integrator: {type: velocity_verlet, dt: 1.0e-6}
run: {time: 0.001}
