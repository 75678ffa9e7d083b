#!/usr/bin/env python3
"""Derives the two limits each integrator plugin publishes (Integrator::stable_omega_dt and
Integrator::viscous_rate_limit) from the schemes' amplification matrices on scalar model
problems, so the constants in plugins/integrators/*.cpp can be checked rather than trusted.

  stable_omega_dt:    undamped linear contact x'' = -omega^2 x; the largest omega*dt at which
                      the spectral radius stays below 1.01 (growth under 1 % per step).
  viscous_rate_limit: viscous decay v' = -rate v; the largest rate*dt at which the velocity the
                      next force evaluation sees never reverses sign after a kick (it is also,
                      to 1e-3, the rate that decays fastest).

Needs numpy (Debian: /usr/bin/python3 with python3-numpy). Prints a markdown table."""
import sys
from math import factorial

try:
    import numpy as np
except ImportError:
    sys.exit("integrator_limits.py needs numpy: run it with /usr/bin/python3 (Debian python3-numpy)")

GEAR = {3: [1/6, 5/6, 1, 1/3], 4: [19/90, 3/4, 1, 1/2, 1/12], 5: [3/16, 251/360, 1, 11/18, 1/6, 1/60]}


def gear_matrix(order, position_gain, velocity_gain):
    """State D_0..D_order (dt = 1); the force is a = position_gain*x + velocity_gain*v at the
    predicted state; one correction D_k += c_k k!/2 (a - D_2)."""
    n = order + 1
    predict = np.array([[1 / factorial(m - k) if m >= k else 0.0 for m in range(n)] for k in range(n)])
    gain = np.array([GEAR[order][k] * 0.5 * factorial(k) for k in range(n)])
    error = np.zeros(n)
    error[0], error[1], error[2] = position_gain, velocity_gain, -1.0
    return (np.eye(n) + np.outer(gain, error)) @ predict


def oscillator(name, y):
    """Amplification matrix for a = -y^2 x (dt = 1)."""
    k = y * y
    if name in ("velocity_verlet", "velocity_verlet (predicted)"):
        kick = np.array([[1, 0], [-k / 2, 1]])
        return kick @ np.array([[1, 1], [0, 1]]) @ kick
    if name == "symplectic_euler":
        return np.array([[1, 1], [0, 1]]) @ np.array([[1, 0], [-k, 1]])
    if name == "beeman":  # state (x, v, a_prev)
        a, a_prev = np.array([-k, 0, 0]), np.array([0, 0, 1.0])
        x_new = np.array([1, 1, 0]) + (4 * a - a_prev) / 6
        v_new = np.array([0, 1, 0]) + (2 * (-k * x_new) + 5 * a - a_prev) / 6
        return np.array([x_new, v_new, a])
    return gear_matrix(int(name[-1]), -k, 0.0)


def viscous(name, x):
    """(matrix, row giving the velocity the force sees) for a = -x v (dt = 1)."""
    if name in ("velocity_verlet", "symplectic_euler"):
        return np.array([[1 - x]]), np.array([1.0])
    if name == "velocity_verlet (predicted)":  # state (v, a): a' = -x (v + a), v' = v + a/2 + a'/2
        return np.array([[1 - x / 2, 0.5 - x / 2], [-x, -x]]), np.array([1.0, 1.0])
    if name == "beeman":  # state (v, a, a_prev); the force sees v + (3a - a_prev)/2
        seen = np.array([1, 1.5, -0.5])
        a_new = -x * seen
        return np.array([np.array([1, 5 / 6, -1 / 6]) + a_new / 3, a_new, [0, 1, 0]]), seen
    order = int(name[-1])
    m = gear_matrix(order, 0.0, -x)
    return m, np.array([0.0] + [1 / factorial(j - 1) for j in range(1, order + 1)])  # predicted D_1


def stable_omega_dt(name):
    for y in np.linspace(1e-3, 3, 30000):
        if max(abs(np.linalg.eigvals(oscillator(name, y)))) > 1.01:
            return y
    return float("inf")


def viscous_rate_limit(name):
    for x in np.linspace(1e-3, 2, 8000):
        m, seen = viscous(name, x)
        s = np.zeros(m.shape[0])
        s[0] = 1.0 if seen[0] else 0.0
        if not seen[0]:
            s[1] = 1.0
        for _ in range(600):
            if seen @ s < -1e-9:
                return x
            s = m @ s
    return float("inf")


def main():
    names = ["velocity_verlet", "velocity_verlet (predicted)", "symplectic_euler", "beeman", "gear3", "gear4", "gear5"]
    print("| integrator | stable_omega_dt | viscous_rate_limit |")
    print("|---|---|---|")
    for name in names:
        print(f"| {name} | {stable_omega_dt(name):.3f} | {viscous_rate_limit(name):.3f} |")


if __name__ == "__main__":
    main()
