"""Independent high-precision references for the DCM tests (mpmath quadrature).

The coefficients are computed from the convolution integrals of NOTES.md, not from the
closed forms the package uses:
  xi(t) = e^{(t-T)/b} xi_T + (1/b) int_t^T e^{(t-s)/b} v(s) ds,
  x(t)  = e^{-t/b} x_0 + (1/b) int_0^t e^{-(t-s)/b} xi(s) ds.
"""

import mpmath as mp

mp.mp.dps = 40


def poly(coefficients):
    cs = [mp.mpf(c) for c in coefficients]
    return lambda tau: sum(c * tau**k for k, c in enumerate(cs))


def reference_coefficients(t, T, b, coefficients):
    """(alpha, beta, gamma)_xi and (alpha, beta, gamma, delta)_x by quadrature, as mpf."""
    t, T, b = mp.mpf(t), mp.mpf(T), mp.mpf(b)
    s = poly(coefficients)
    f = lambda q: s(q / T)  # noqa: E731
    gamma_xi = mp.e ** ((t - T) / b)
    beta_xi = mp.quad(lambda q: mp.e ** ((t - q) / b) * f(q), [t, T]) / b if t < T else mp.mpf(0)
    alpha_xi = (1 - gamma_xi) - beta_xi
    # x(t) weights: substitute xi(s) and swap the order of integration.
    kernel = lambda q: mp.e ** (-abs(t - q) / b) - mp.e ** (-(t + q) / b)  # noqa: E731
    pts = [0, t, T] if 0 < t < T else [0, T]
    beta_x = mp.quad(lambda q: f(q) * kernel(q), pts) / (2 * b)
    alpha_x = mp.quad(lambda q: (1 - f(q)) * kernel(q), pts) / (2 * b)
    gamma_x = (mp.e ** (t / b) - mp.e ** (-t / b)) / (2 * mp.e ** (T / b))
    delta_x = mp.e ** (-t / b)
    return (alpha_xi, beta_xi, gamma_xi), (alpha_x, beta_x, gamma_x, delta_x)


def reference_waypoints(V, xi_f, x_s, durations, b, coefficients):
    """DCM and CoM waypoints by the backward/forward recursion with quadrature coefficients."""
    n = len(V)
    V = [[mp.mpf(c) for c in row] for row in V]
    xi = [None] * n
    xi[-1] = [mp.mpf(c) for c in xi_f]
    x = [None] * n
    x[0] = [mp.mpf(c) for c in x_s]
    start, end = [], []
    for T in durations:
        start.append(reference_coefficients(0, T, b, coefficients)[0])
        end.append(reference_coefficients(T, T, b, coefficients)[1])
    for i in range(n - 2, -1, -1):
        a, be, g = start[i]
        xi[i] = [a * V[i][k] + be * V[i + 1][k] + g * xi[i + 1][k] for k in range(3)]
    for i in range(n - 1):
        a, be, g, d = end[i]
        x[i + 1] = [
            a * V[i][k] + be * V[i + 1][k] + g * xi[i + 1][k] + d * x[i][k] for k in range(3)
        ]
    return xi, x


def reference_xc(durations, b, coefficients):
    """XC (28) as an (n, n + 2) list of mpf rows, columns ``[V; xi_f; x_s]``, by the recursions
    ``xi_k = a_k v_k + b_k v_{k+1} + g_k xi_{k+1}`` and
    ``x_{k+1} = A_k v_k + B_k v_{k+1} + G_k xi_{k+1} + D_k x_k`` with quadrature coefficients."""
    n = len(durations) + 1
    unit = [[mp.mpf(int(i == j)) for j in range(n + 2)] for i in range(n + 2)]
    start = [reference_coefficients(0, T, b, coefficients)[0] for T in durations]
    end = [reference_coefficients(T, T, b, coefficients)[1] for T in durations]
    xi = [None] * n
    xi[-1] = unit[n]
    for k in range(n - 2, -1, -1):
        a, be, g = start[k]
        xi[k] = [a * unit[k][j] + be * unit[k + 1][j] + g * xi[k + 1][j] for j in range(n + 2)]
    x = [None] * n
    x[0] = unit[n + 1]
    for k in range(n - 1):
        A, B, G, D = end[k]
        x[k + 1] = [
            A * unit[k][j] + B * unit[k + 1][j] + G * xi[k + 1][j] + D * x[k][j]
            for j in range(n + 2)
        ]
    return x
