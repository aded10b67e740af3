#!/usr/bin/python3
"""SciPy's robust least squares on the Misra1a model y = b1 (1 - exp(-b2 x)): the peer of
the robust-fit test in tests/test_nls.cpp.

    scipy_robust_fit.py LOSS F_SCALE B1 B2 DATA_FILE

LOSS is a scipy.optimize.least_squares loss (linear, huber, soft_l1, cauchy, arctan),
F_SCALE its f_scale, (B1, B2) the start, DATA_FILE lines "x y". Prints one line
"b1 b2 cost" (%.17g), cost = 0.5 sum rho(r_i^2) as least_squares defines it. Exit status 2
when SciPy is missing (the test then skips), 1 when the solve fails.
"""
import sys

try:
    import numpy as np
    from scipy.optimize import least_squares
except ImportError as e:  # the test skips with this message
    print("scipy unavailable: %s" % e)
    sys.exit(2)


def main():
    if len(sys.argv) != 6:
        print(__doc__)
        return 1
    loss, f_scale = sys.argv[1], float(sys.argv[2])
    b0 = np.array([float(sys.argv[3]), float(sys.argv[4])])
    data = np.loadtxt(sys.argv[5], ndmin=2)
    x, y = data[:, 0], data[:, 1]

    def fun(b):
        return b[0] * (1.0 - np.exp(-b[1] * x)) - y

    def jac(b):
        e = np.exp(-b[1] * x)
        return np.column_stack((1.0 - e, b[0] * x * e))

    # Tolerances at their floor (machine epsilon): the solve runs to the precision of the
    # cost, like the solver under test.
    eps = np.finfo(float).eps
    res = least_squares(fun, b0, jac=jac, loss=loss, f_scale=f_scale, method="trf", x_scale="jac",
                        ftol=eps, xtol=eps, gtol=eps, max_nfev=10000)
    if not res.success:
        print("least_squares failed: %s" % res.message)
        return 1
    print("%.17g %.17g %.17g" % (res.x[0], res.x[1], res.cost))
    return 0


if __name__ == "__main__":
    sys.exit(main())
