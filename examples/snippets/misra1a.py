import pathlib
import numpy as np
import juggler

# NIST StRD Misra1a (data/nist/Misra1a.dat): y = b1 (1 - exp(-b2 x)), from start 1
repo = pathlib.Path(__file__).resolve().parents[2]
lines = (repo / "data" / "nist" / "Misra1a.dat").read_text().splitlines()
first = max(i for i, l in enumerate(lines) if l.strip().startswith("Data:")) + 1  # the table
y, x = np.array([[float(v) for v in l.split()] for l in lines[first:] if l.strip()]).T
r = juggler.least_squares(lambda b: b[0] * (1 - np.exp(-b[1] * x)) - y, [500, 1e-4],
                          jac=lambda b: np.column_stack([1 - np.exp(-b[1] * x),
                                                         b[0] * x * np.exp(-b[1] * x)]))
sd = np.sqrt(np.diag(r.covariance))
print(r.status, "b = ({:.6e}, {:.6e}) sd = ({:.6e}, {:.6e}) rss = {:.6e}".format(*r.x, *sd, 2 * r.cost))
