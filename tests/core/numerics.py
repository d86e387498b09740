import numpy as np


def rel_norm_err(a, b):
    """Normwise relative error max|a - b| / max|b| over a grid."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
