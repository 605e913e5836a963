"""Named physics presets of the simulator, without importing it (the CLI's option choices).

:func:`frbd_data.physics.simulator.model_for` turns a name into :class:`ModelOptions`.
"""

from __future__ import annotations

#: preset name -> what it simulates (``--physics`` of ``frbd benchmark`` and ``frbd reproduce paper``)
PHYSICS_HELP = {
    "v1": "the default model (massless balls, kinematic cage, no unbalance)",
    "v2": "multirate stepping, shaft unbalance G 6.3 and the traction-driven cage (ModelOptions.v2)",
    "v2-kinematic-cage": "v2 with the kinematic cage of v1",
    "v2-ball-mass": "v2 with balls with mass (ModelOptions.ball_mass)",
}
PHYSICS = tuple(PHYSICS_HELP)
#: the ``--physics`` option's help line of every command that has it
PHYSICS_OPTION_HELP = (
    "Simulator physics: v1 the default model, v2 multirate stepping, shaft unbalance G 6.3 and the "
    "traction-driven cage, v2-kinematic-cage v2 with the kinematic cage, v2-ball-mass v2 with balls "
    "with mass."
)
