"""Controller kind ``example-pd``: T_m = kp (N x3d - theta_m) - kd omega_m (motor side).

The spec only (no numba import): gearplay reads its design keys when it loads a scenario.
"""

from gearplay.control import ControllerSpec, DesignKey

SPEC = ControllerSpec(
    "example-pd",
    module="gearplay_example_pd.kernels",
    sampled_only=True,
    signals=("motor_error",),
    doc="motor-side PD on the load reference (examples/plugin)",
    design_keys=(
        DesignKey("kp", float, 2.0, "N m/rad", "position gain", lo=0.0, hi=1e6),
        DesignKey("kd", float, 0.2, "N m s/rad", "speed gain", lo=0.0, hi=1e6),
    ),
)
