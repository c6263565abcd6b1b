"""A run that diverges under LuGre friction too stiff for its step names it."""

from __future__ import annotations

import pytest

from adaptive_rfpt.scenarios import Scenario
from adaptive_rfpt.simulation import DivergenceError

#: A light link (0.2 kg at 0.1 m: (H^-1)_jj = 1 / 0.0021 = 476 kg^-1 m^-2).
LIGHT = """<robot name="light"><link name="base"/>
  <joint name="lift" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="3" velocity="5"/></joint>
  <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="0.2"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
</robot>"""


def light_run(sigma0: float, sigma1: float, bristle: str = "exact") -> Scenario:
    return Scenario(name="light", robot={"name": LIGHT}, trajectory={"type": "excitation"},
                    duration=0.02, parameter_space="base",
                    disturbances=[{"type": "lugre", "joints": ["lift"], "sigma0": sigma0,
                                   "sigma1": sigma1, "Fc": 0.1, "Fs": 0.15,
                                   "bristle": bristle}])


def test_a_divergence_under_stiff_lugre_names_it_with_its_numbers():
    with pytest.raises(DivergenceError) as info:
        light_run(1e5, 1e5 ** 0.5, bristle="explicit").run()
    message = str(info.value)
    assert "likely cause: the LuGre friction at 'lift'" in message
    # dt (sigma1 + sigma2) m = 1e-4 * (316.2 + 0.4) * 476.2 = 15.1
    assert "dt (sigma1 + sigma2) m = 15.1" in message
    assert "lower dt, or scale sigma0 and sigma1 down to the joint" in message


def test_the_exact_bristle_update_survives_what_the_explicit_step_does_not():
    assert light_run(1e5, 1e5 ** 0.5).run().status == "completed"


def test_lugre_scaled_to_the_joint_runs():
    result = light_run(1e3, 1.0).run()
    assert result.status == "completed"
    assert abs(result.e).max() < 1e-2
