"""Injury in a trial: the harm §4 names, "hard impacts and stress forces to the head and neck,
as well as friction burns on the back", tallied physics step by physics step.

Two terms, each in its own unit, and their priced sum:

* ``injury_head`` (N·s): the contact impulse on the head (the head capsule reaches down to
  the neck joint, so it is the head and neck) above what resting on the ground, or pressing
  it there, gives: the sum over physics steps of max(0, normal force - ``HEAD_FORCE_THRESHOLD``) x dt.
* ``injury_back`` (J): friction work on the back and trunk (chest and pelvis): the sum over
  their contacts of |friction force . slip velocity| x dt. Lying or sitting still does no
  work (static friction, no slip); sliding on the back or the seat does, and so does a pose
  held by motors that chatter, which grinds the trunk on the ground where it lies.
* ``injury`` (N·m·s-equivalents): ``HEAD_PRICE x injury_head + BACK_PRICE x injury_back``,
  on the scale of the energy (N·m·s) so that ``safe_efficiency = distance / (energy + k +
  injury_weight x injury)`` weighs the two alike.
"""

from __future__ import annotations

import pybullet as p

HEAD_FORCE_THRESHOLD = 1000.0
"""N. The head's contact force counts above this. Resting on the ground gives about 170 N
(the head's 48 N plus the chest leaning on it, measured lying prone), and the body's own
motors can press the head down with at most a few hundred more (50 N·m of neck or waist over
the 0.15 m to the head's centre is about 350 N): a gait that rests or leans on its head is not
struck. A limp fall from standing strikes the ground at about 4 m/s with 8,000 N for one
physics step, and harder falls give more: a blow, not a load."""

HEAD_PRICE = 100.0
"""N·m·s per N·s of excess head impulse. A limp fall from standing gives about 34 N·s of it
(the head stopping from 4 m/s with the chest behind it), which this prices at 3,400 N·m·s:
about the energy of a whole efficient 20 s gait, so one hard blow to the head costs as much as
the gait itself."""

BACK_PRICE = 1.0
"""N·m·s per J of friction work on the back and trunk. Sliding 1 m on the back (about 300 N
pressed at friction 0.8) does about 240 J; a gait that drags its back 4 m in a trial pays
about 1,000, the same order as its energy, so back-crawling is charged but not forbidden."""


class InjuryTally:
    """The injury terms of one trial so far; :meth:`after_step` after every physics step."""

    def __init__(self, client: int, body: int, ground: tuple[int, ...], head_link: int, trunk_links: tuple[int, ...],
                 dt: float) -> None:
        self.client, self.body, self.ground, self.dt = client, body, ground, dt
        self.head_link, self.trunk_links = head_link, tuple(trunk_links)
        self.head_threshold = HEAD_FORCE_THRESHOLD
        self.head = 0.0
        self.back = 0.0

    @property
    def total(self) -> float:
        return HEAD_PRICE * self.head + BACK_PRICE * self.back

    def after_step(self) -> None:
        c, body = self.client, self.body
        head_force = 0.0
        for ground in self.ground:  # queried link by link: the limbs' contacts are never built
            for cp in p.getContactPoints(bodyA=body, bodyB=ground, linkIndexA=self.head_link, physicsClientId=c):
                head_force += cp[9]
            for link in self.trunk_links:
                contacts = p.getContactPoints(bodyA=body, bodyB=ground, linkIndexA=link, physicsClientId=c)
                if contacts:
                    self.back += self._friction_work(link, contacts)
        if head_force > self.head_threshold:
            self.head += (head_force - self.head_threshold) * self.dt

    def _friction_work(self, link: int, contacts: tuple) -> float:
        """This physics step's friction work (J) at ``link``'s contacts: |f . v| x dt, with v the
        velocity of the link's material point at the contact."""
        com, v, w = self._link_motion(link)
        work = 0.0
        for cp in contacts:
            r = (cp[5][0] - com[0], cp[5][1] - com[1], cp[5][2] - com[2])
            vx = v[0] + w[1] * r[2] - w[2] * r[1]  # v + w x r
            vy = v[1] + w[2] * r[0] - w[0] * r[2]
            vz = v[2] + w[0] * r[1] - w[1] * r[0]
            f1, d1, f2, d2 = cp[10], cp[11], cp[12], cp[13]
            power = f1 * (d1[0] * vx + d1[1] * vy + d1[2] * vz) + f2 * (d2[0] * vx + d2[1] * vy + d2[2] * vz)
            work += abs(power) * self.dt
        return work

    def _link_motion(self, link: int) -> tuple:
        """(centre of mass, linear velocity, angular velocity) of ``link`` (-1: the pelvis), world frame."""
        c = self.client
        if link == -1:
            com = p.getBasePositionAndOrientation(self.body, physicsClientId=c)[0]
            v, w = p.getBaseVelocity(self.body, physicsClientId=c)
            return com, v, w
        s = p.getLinkState(self.body, link, computeLinkVelocity=1, physicsClientId=c)
        return s[0], s[6], s[7]
