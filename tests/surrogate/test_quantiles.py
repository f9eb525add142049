"""surrogate.quantiles gives scipy.stats' numbers, bit for bit, without importing scipy.stats."""

import numpy as np
from scipy import stats

from surrogate.quantiles import f_sf, norm_ppf, t_ppf


def test_the_quantiles_are_scipy_stats_own_bit_for_bit():
    rng = np.random.default_rng(0)
    q = rng.uniform(1e-6, 1 - 1e-6, 10_000)
    df = rng.integers(1, 300, 10_000).astype(float)
    assert np.array_equal(t_ppf(q, df), stats.t.ppf(q, df))
    assert np.array_equal(norm_ppf(q), stats.norm.ppf(q))
    x = rng.uniform(0, 60, 10_000)
    d1 = rng.integers(1, 12, 10_000).astype(float)
    assert np.array_equal(f_sf(x, d1, df), stats.f.sf(x, d1, df))
    # the textbook values: t(0.975, 10) = 2.2281, z(0.975) = 1.9600, F(0.95; 2, 10) = 4.1028
    assert round(float(t_ppf(0.975, 10)), 4) == 2.2281
    assert round(float(norm_ppf(0.975)), 4) == 1.96
    assert abs(float(f_sf(4.1028, 2, 10)) - 0.05) < 1e-4
