"""The public contract checkers (sharewalk.testing) pass on every registered strategy and
walker, and fail with a clear message on broken ones (issue 11)."""

import dataclasses

import numpy as np
import pytest

from sharewalk.contract import Command, ControllerBase
from sharewalk.control.registry import STRATEGIES, StrategySpec, register
from sharewalk.geometry import Path
from sharewalk.models import WALKERS
from sharewalk.testing import ContractError, check_controller, check_registered_strategies, check_walker

PATH = Path.from_waypoints([[0, 0], [4, 2], [8, -1], [12, 1]])
CASES = [(name, variant) for name, spec in STRATEGIES.items() for variant in spec.variants()]


@pytest.mark.parametrize("name, variant", CASES)
def test_every_registered_strategy_keeps_the_contract(name, variant):
    spec = STRATEGIES[name]
    for vehicle in spec.vehicles:
        check_controller(spec.build(PATH, None, WALKERS[vehicle]().geometry, variant))


@pytest.mark.parametrize("model", sorted(WALKERS))
def test_every_walker_keeps_the_contract(model):
    check_walker(WALKERS[model]())


def test_the_registry_check_runs_every_strategy():
    seen = []
    check_registered_strategies(seen.append)
    assert len(seen) == len(CASES)


class _Broken(ControllerBase):
    """A strategy of the user's: returns what ``kind`` says."""

    def __init__(self, kind):
        self.kind = kind

    def init(self, batch, observation=None):
        return np.zeros(batch)

    def step(self, state, obs, dt):
        n = len(obs.x)
        omega, authority = np.zeros(n), np.zeros(n)
        if self.kind == "nan":
            omega = np.full(n, np.nan)
        elif self.kind == "shape":
            omega = np.zeros(n + 1)
        elif self.kind == "authority":
            authority = np.full(n, 2.0)
        elif self.kind == "device":
            return state, Command(authority=authority, omega=omega, actuators={"brake": np.ones(n)})
        elif self.kind == "no release":
            authority = np.ones(n)
        elif self.kind == "batch":  # walkers see each other: a batch is not N single runs
            omega = np.full(n, float(np.mean(obs.x)))
        return state, Command(authority=authority, omega=omega)


@pytest.mark.parametrize("kind, message", [
    ("nan", "command.omega is not finite"),
    ("shape", r"command.omega has shape \(6,\), expected \(5,\)"),
    ("authority", r"authority must lie in \[0, 1\]"),
    ("device", r"commands devices \['brake'\] it does not declare"),
    ("no release", "must release the walker"),
    ("batch", "a batch of N must equal N single runs"),
])
def test_a_broken_strategy_fails_with_a_clear_message(kind, message):
    with pytest.raises(ContractError, match=message):
        check_controller(_Broken(kind))


def test_a_strategy_without_the_protocol_attributes_is_told_what_to_inherit():
    class Bare:
        def init(self, batch, observation=None):
            return None

        def step(self, state, obs, dt):
            return state, Command(np.zeros(len(obs.x)), np.zeros(len(obs.x)))

    with pytest.raises(ContractError, match="missing attribute 'actuators'.*ControllerBase"):
        check_controller(Bare())


def test_a_users_strategy_registers_and_is_checked_like_ours():
    @dataclasses.dataclass(frozen=True)
    class NoParams:
        pass

    spec = StrategySpec("test_idle", "does nothing", "", ("unicycle",), {"": NoParams},
                        lambda path, params, geometry, variant: _Broken("ok"))
    register(spec)
    try:
        with pytest.raises(ValueError, match="already registered"):
            register(spec)
        check_controller(STRATEGIES["test_idle"].build(PATH))
    finally:
        del STRATEGIES["test_idle"]


def test_a_broken_walker_fails_with_a_clear_message():
    class Stuck(WALKERS["unicycle"]):
        def step(self, state, intent, command, dt):
            state, motion = super().step(state, intent, command, dt)
            return state, motion._replace(v=motion.v * 0.0)

    with pytest.raises(ContractError, match="must move at its user's forward speed"):
        check_walker(Stuck())


def test_every_controller_class_takes_path_params_geometry():
    """Issue 11: one constructor shape; the walker's geometry gives b and d."""
    from sharewalk.control.steering_experiments import PositionSteering, PositionSteeringParams, SingularSteering
    from sharewalk.models import WalkerGeometry

    g = WalkerGeometry(axle_length=0.6, wheel_radius=0.12, front_distance=0.7)
    for spec in STRATEGIES.values():
        for variant in spec.variants():
            ctrl = spec.build(PATH, None, g, variant)
            for attr, want in (("axle_length", 0.6), ("wheel_radius", 0.12), ("front_distance", 0.7)):
                if hasattr(ctrl, attr):
                    assert getattr(ctrl, attr) == want, (spec.name, attr)
    assert PositionSteering(PATH, PositionSteeringParams(position_gain=4.0), g).position_gain == 4.0
    assert SingularSteering(PATH, None, g).front_distance == 0.7
    from sharewalk.control.stiffness import VariableStiffness

    with pytest.raises(TypeError, match="geometry must be a WalkerGeometry.*front_distance=0.6"):
        VariableStiffness(PATH, None, 0.6)  # the old positional front distance is told what to do


def test_every_registered_group_strategy_keeps_the_contract():
    from sharewalk.testing import check_registered_group_strategies

    seen = []
    check_registered_group_strategies(seen.append)
    assert seen == ["social_force (open space): ok", "social_force (department): ok"]


def test_the_group_checker_catches_a_batch_that_mixes_its_groups():
    """A controller whose groups feel each other breaks "G groups = G single groups"."""
    import pytest

    from sharewalk.group.controller import SocialForceController
    from sharewalk.testing import ContractError, check_group_controller

    class Mixed(SocialForceController):
        def step(self, state, observation, dt):
            state, cmd = super().step(state, observation, dt)
            omega = cmd.omega + np.mean(observation.x)  # every walker sees the whole batch
            return state, type(cmd)(authority=cmd.authority, omega=omega, actuators=cmd.actuators,
                                    signals=cmd.signals)

    with pytest.raises(ContractError, match="a batch of G groups must equal G single groups"):
        check_group_controller(Mixed([[5.0, 5.0]], 2))


def test_the_walker_checker_catches_a_hold_that_does_not_stop_the_walker():
    from sharewalk.models import DiffDriveWalker, UnicycleWalker

    class FakeHold(UnicycleWalker):
        def hold_command(self, batch):  # authority, but a unicycle's robot only turns it
            z = np.zeros(batch)
            return Command(authority=np.ones(batch), omega=z)

    with pytest.raises(ContractError, match="hold_command"):
        check_walker(FakeHold())
    check_walker(DiffDriveWalker())  # its motors stop it
