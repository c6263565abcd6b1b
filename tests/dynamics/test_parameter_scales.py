"""The physical scale of every parameter of a space (docs/method.md §18)."""

from __future__ import annotations

import numpy as np

from adaptive_rfpt.controllers.least_squares_gain import gain_shape
from adaptive_rfpt.dynamics import make_parameter_space, paper_space
from adaptive_rfpt.dynamics.parameter_scales import link_scales, parameter_scales


def test_a_link_has_the_scales_of_its_mass_and_radius_of_gyration():
    # m = 2 kg, inertia about the joint frame diag(0.3, 0.5, 0.2): r² = 1.0 / 4 = 0.25.
    phi = np.array([2.0, 0.1, -0.2, 0.0, 0.3, 0.01, 0.5, 0.0, 0.0, 0.2,
                    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    s = link_scales(phi)
    np.testing.assert_allclose(s[:10], [2.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
                               rtol=1e-15)
    np.testing.assert_array_equal(s[10:], 0.0)  # a link without mass


def test_every_space_with_links_has_scales(ur5_dyn, cbh_dyn):
    full = make_parameter_space("full", ur5_dyn)
    s_full = parameter_scales(full)
    np.testing.assert_array_equal(s_full, link_scales(ur5_dyn.inertial_parameters()))
    split = parameter_scales(make_parameter_space("split-gravity", ur5_dyn))
    np.testing.assert_array_equal(split, np.concatenate([s_full, s_full]))
    base = make_parameter_space("base", ur5_dyn)
    s_base = parameter_scales(base)
    np.testing.assert_allclose(s_base, np.abs(base.K) @ s_full, rtol=1e-15)
    assert np.all(s_base > 0.0)
    # The ur5's wrist parameters are about 1/140 of its shoulder's.
    assert s_base.max() / s_base.min() > 100.0
    # Joint columns have no link scale, and neither has a base parameter holding one.
    columns = make_parameter_space("base", ur5_dyn, viscous=["elbow_joint"],
                                   armature=["wrist_1_joint"])
    s_columns = parameter_scales(columns)
    assert s_columns.shape == (columns.dim,)
    free = [i for i, name in enumerate(columns.names) if ".F_v" in name or ".I_a" in name]
    assert free and np.all(np.isnan(s_columns[free]))
    assert parameter_scales(paper_space(cbh_dyn)) is None


def test_the_shape_has_a_mean_of_one_and_ones_where_no_scale_is_known():
    shape = gain_shape(np.array([1.0, 10.0, np.nan, 0.0]), 4, floor=1e-3)
    s2 = np.array([1.0, 100.0, 1e-4])
    np.testing.assert_allclose(shape[[0, 1, 3]], s2 / s2.mean(), rtol=1e-15)
    assert shape[2] == 1.0
    np.testing.assert_array_equal(gain_shape(None, 3), np.ones(3))
    np.testing.assert_array_equal(gain_shape(np.full(2, np.nan), 2), np.ones(2))
