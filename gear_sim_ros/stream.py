"""The simulator as a stream of blocks, with condition changes (no rclpy).

:class:`VibrationStream` is what the simulator node runs: it produces
contiguous blocks, applies parameter changes at the next block boundary and
scenario changes at their exact sample, and reports every change with the
sample index from which it holds, so the recording carries its own labels.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .physics.model import Condition
from .physics.simulator import GearboxSimulator, SimBlock
from .scenario import Scenario, apply_changes


@dataclass
class StreamBlock:
    block: SimBlock
    # (first sample index at which it holds, condition, coulomb mu in use) for
    # each change in this block: the mu of that condition's own tables, not the
    # last ones of the block
    changes: list = field(default_factory=list)


class VibrationStream:
    def __init__(self, sim: GearboxSimulator, scenario: Scenario | None = None):
        self.sim = sim
        self.scenario = scenario
        self._pending: Condition | None = None
        self._next_step = 0
        self._started = False

    @property
    def condition(self) -> Condition:
        """The condition that the next block will start with."""
        return self._pending or self.sim.condition

    def request(self, **changes) -> Condition:
        """Validate engineering-unit changes now; apply them at the next block.

        Raises :class:`~gear_sim_ros.errors.GearSimError` (nothing changes) if
        a value is not allowed.
        """
        new = apply_changes(self.condition, changes)
        new.check_for(self.sim.params.geometry)
        self._pending = new
        return new

    def next_block(self, n: int) -> StreamBlock:
        """The next ``n`` samples, with the condition changes that start in them."""
        sim = self.sim
        changes = []
        if not self._started:
            changes.append((sim.sample_index, sim.condition, sim.table.coulomb_mu))
            self._started = True
        if self._pending is not None:
            sim.set_condition(self._pending)
            changes.append((sim.sample_index, sim.condition, sim.table.coulomb_mu))
            self._pending = None
        end = sim.sample_index + n
        parts = []
        fs = sim.params.sample_rate
        while self.scenario is not None and self._next_step < len(self.scenario.steps):
            step = self.scenario.steps[self._next_step]
            at = max(self.scenario.index_of(step, fs), sim.sample_index)
            if at >= end:
                break
            if at > sim.sample_index:
                parts.append(sim.advance(at - sim.sample_index))
            sim.set_condition(apply_changes(sim.condition, step.changes))
            if changes and changes[-1][0] == sim.sample_index:
                changes[-1] = (sim.sample_index, sim.condition, sim.table.coulomb_mu)
            else:
                changes.append((sim.sample_index, sim.condition, sim.table.coulomb_mu))
            self._next_step += 1
        if end > sim.sample_index:
            parts.append(sim.advance(end - sim.sample_index))
        block = parts[0] if len(parts) == 1 else SimBlock.concatenate(parts)
        return StreamBlock(block, changes)
