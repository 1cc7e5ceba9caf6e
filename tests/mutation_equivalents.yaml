# Surviving mutants of `make mutation` that change nothing a user could see, with the reason
# (.ci/mutation_report.py leaves them out of the score). One entry per mutant: its module, its
# change as the removed (-) and added (+) lines, stripped, and why it is equivalent. An entry
# that no survivor matches any more is reported, so that the list follows the code.

- module: spft_drake/systems/interactive_operator.py
  change: '- for name, p in zip(self._pivot_names, self._pivots, strict=True):

    + for name, p in zip(self._pivot_names, self._pivots, strict=None):

    '
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: '- for name, p in zip(self._pivot_names, self._pivots, strict=True):

    + for name, p in zip(self._pivot_names, self._pivots, ):

    '
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: '- for name, p in zip(self._pivot_names, self._pivots, strict=True):

    + for name, p in zip(self._pivot_names, self._pivots, strict=False):

    '
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: '- a = np.zeros(4)

    + a = np.zeros(5)

    '
  reason: only the first four axes are filled (n = min(len(axes), 4)) and read; a fifth zero is never used
- module: spft_drake/core/wrench.py
  change: '- n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]

    + n = L / np.sqrt(np.einsum("...IJ,...IJ->...I", L, L))[..., None]

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/wrench.py
  change: '- hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, strict=True)]))

    + hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, strict=None)]))

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, strict=True)]))

    + hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, )]))

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, strict=True)]))

    + hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, strict=False)]))

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- key = id(geometry)

    + key = None

    '
  reason: 'a cache: computing the joints'' lists again, or keeping every geometry under one key, gives the same lists, and the identity check keeps a stale entry from being used'
- module: spft_drake/core/wrench.py
  change: '- key = id(geometry)

    + key = id(None)

    '
  reason: 'a cache: computing the joints'' lists again, or keeping every geometry under one key, gives the same lists, and the identity check keeps a stale entry from being used'
- module: spft_drake/core/wrench.py
  change: '- hit = _JOINTS_CACHE.get(key)

    + hit = None

    '
  reason: 'a cache: computing the joints'' lists again, or keeping every geometry under one key, gives the same lists, and the identity check keeps a stale entry from being used'
- module: spft_drake/core/wrench.py
  change: '- hit = _JOINTS_CACHE.get(key)

    + hit = _JOINTS_CACHE.get(None)

    '
  reason: 'a cache: computing the joints'' lists again, or keeping every geometry under one key, gives the same lists, and the identity check keeps a stale entry from being used'
- module: spft_drake/core/wrench.py
  change: '- if hit is None or hit[0] is not geometry:

    + if hit is None or hit[1] is not geometry:

    '
  reason: 'a cache: computing the joints'' lists again, or keeping every geometry under one key, gives the same lists, and the identity check keeps a stale entry from being used'
- module: spft_drake/core/wrench.py
  change: '- if hit is None or hit[0] is not geometry:

    + if hit is None or hit[0] is geometry:

    '
  reason: 'a cache: computing the joints'' lists again, or keeping every geometry under one key, gives the same lists, and the identity check keeps a stale entry from being used'
- module: spft_drake/core/wrench.py
  change: '- A, B = (np.asarray(v, dtype=float).tolist() for v in (geometry.A, geometry.B))

    + A, B = (np.asarray(v, dtype=None).tolist() for v in (geometry.A, geometry.B))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- A, B = (np.asarray(v, dtype=float).tolist() for v in (geometry.A, geometry.B))

    + A, B = (np.asarray(v, ).tolist() for v in (geometry.A, geometry.B))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- forces = np.asarray(forces, dtype=float)

    + forces = np.asarray(forces, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- forces = np.asarray(forces, dtype=float)

    + forces = np.asarray(forces, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), forces, strict=True

    + platform_joints(geometry), leg_directions_one(geometry, q), forces, strict=None

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), forces, strict=True

    - ):

    + platform_joints(geometry), leg_directions_one(geometry, q), forces, ):

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), forces, strict=True

    + platform_joints(geometry), leg_directions_one(geometry, q), forces, strict=False

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- return np.einsum("...ij,...j->...i", G, forces)

    + return np.einsum("...IJ,...J->...I", G, forces)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/wrench.py
  change: '- W = np.asarray(wrench, dtype=float)

    + W = np.asarray(wrench, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- W = np.asarray(wrench, dtype=float)

    + W = np.asarray(wrench, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- force_P = np.asarray(force_P, dtype=float)

    + force_P = np.asarray(force_P, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- force_P = np.asarray(force_P, dtype=float)

    + force_P = np.asarray(force_P, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- return np.concatenate([force_P, np.cross(np.asarray(point_P, dtype=float), force_P)], axis=-1)

    + return np.concatenate([force_P, np.cross(np.asarray(point_P, dtype=None), force_P)], axis=-1)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- return np.concatenate([force_P, np.cross(np.asarray(point_P, dtype=float), force_P)], axis=-1)

    + return np.concatenate([force_P, np.cross(np.asarray(point_P, ), force_P)], axis=-1)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- w = np.asarray(wrench, dtype=float)

    + w = np.asarray(wrench, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- w = np.asarray(wrench, dtype=float)

    + w = np.asarray(wrench, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- return np.concatenate([F, w[..., 3:] - np.cross(np.asarray(point_P, dtype=float), F)], axis=-1)

    + return np.concatenate([F, w[..., 3:] - np.cross(np.asarray(point_P, dtype=None), F)], axis=-1)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/wrench.py
  change: '- return np.concatenate([F, w[..., 3:] - np.cross(np.asarray(point_P, dtype=float), F)], axis=-1)

    + return np.concatenate([F, w[..., 3:] - np.cross(np.asarray(point_P, ), F)], axis=-1)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- perp = S_G[..., None, :] - np.einsum("...ij,...j->...i", S, S_G)[..., None] * S

    + perp = S_G[..., None, :] - np.einsum("...IJ,...J->...I", S, S_G)[..., None] * S

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/gravity_extended.py
  change: '- return np.stack([np.einsum("...i,...ik->...k", 1.0 / lengths, per_leg), per_leg.sum(axis=-2)], axis=-1)

    + return np.stack([np.einsum("...I,...IK->...K", 1.0 / lengths, per_leg), per_leg.sum(axis=-2)], axis=-1)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/gravity_extended.py
  change: '- poses = np.asarray(poses, dtype=float)

    + poses = np.asarray(poses, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- poses = np.asarray(poses, dtype=float)

    + poses = np.asarray(poses, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- return _extended_wrench_batch(geometry, q.reshape(-1, 6), leg_parameters, offsets).reshape(q.shape)

    + return _extended_wrench_batch(geometry, q.reshape(-2, 6), leg_parameters, offsets).reshape(q.shape)

    '
  reason: 'numpy takes any negative size as the one to infer: reshape(-2, 6) is reshape(-1, 6)'
- module: spft_drake/core/gravity_extended.py
  change: '- x, y, z, a, b, c = np.asarray(q, dtype=float).T

    + x, y, z, a, b, c = np.asarray(q, dtype=None).T

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- x, y, z, a, b, c = np.asarray(q, dtype=float).T

    + x, y, z, a, b, c = np.asarray(q, ).T

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- np.asarray(geometry.A, float).T[:, :, None],

    + np.asarray(geometry.A, None).T[:, :, None],

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- np.asarray(geometry.A, float).T[:, :, None],

    + np.asarray(geometry.A, ).T[:, :, None],

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- np.asarray(geometry.B, float).T[:, :, None],

    + np.asarray(geometry.B, None).T[:, :, None],

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- np.asarray(geometry.B, float).T[:, :, None],

    + np.asarray(geometry.B, ).T[:, :, None],

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- o = np.asarray(offsets, dtype=float)[:, None]

    + o = np.asarray(offsets, dtype=None)[:, None]

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- o = np.asarray(offsets, dtype=float)[:, None]

    + o = np.asarray(offsets, )[:, None]

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity_extended.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), offsets, strict=True

    + platform_joints(geometry), leg_directions_one(geometry, q), offsets, strict=None

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/gravity_extended.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), offsets, strict=True

    - ):

    + platform_joints(geometry), leg_directions_one(geometry, q), offsets, ):

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/gravity_extended.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), offsets, strict=True

    + platform_joints(geometry), leg_directions_one(geometry, q), offsets, strict=False

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/intention.py
  change: '- z.flags.writeable = False  # shared by every idle result: nobody may write into it

    + z.flags.writeable = None  # shared by every idle result: nobody may write into it

    '
  reason: numpy takes the flag as a truth value, and None is false, as False is
- module: spft_drake/core/intention.py
  change: '- w = np.asarray(wrench, dtype=float)

    + w = np.asarray(wrench, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/intention.py
  change: '- w = np.asarray(wrench, dtype=float)

    + w = np.asarray(wrench, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/intention.py
  change: '- motion = _ROTATE if (rm > 1.0 and rm * keep > rf) else _TRANSLATE

    + motion = _ROTATE if (rm >= 1.0 and rm * keep > rf) else _TRANSLATE

    '
  reason: in this branch rf >= keep, so rm * keep > rf already makes rm > 1; rm = 1 cannot pass either test
- module: spft_drake/core/intention.py
  change: '- motion = _TRANSLATE if (rf > 1.0 and rf * keep > rm) else _ROTATE

    + motion = _TRANSLATE if (rf >= 1.0 and rf * keep > rm) else _ROTATE

    '
  reason: in this branch rm >= keep, so rf * keep > rm already makes rf > 1; rf = 1 cannot pass either test
- module: spft_drake/systems/intention_recognition.py
  change: '- point = np.zeros(3) if operator_point is None else np.asarray(operator_point, dtype=float)

    + point = np.zeros(3) if operator_point is None else np.asarray(operator_point, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/systems/intention_recognition.py
  change: '- point = np.zeros(3) if operator_point is None else np.asarray(operator_point, dtype=float)

    + point = np.zeros(3) if operator_point is None else np.asarray(operator_point, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/systems/intention_recognition.py
  change: '- self._point = tuple(point.tolist()) if point.any() else None

    + self._point = tuple(point.tolist()) if (point.any()) or True else None

    '
  reason: moving the wrench to o1 itself subtracts 0 x F, which leaves every finite number as it is (a non-finite wrench goes to idle either way)
- module: spft_drake/systems/intention_recognition.py
  change: '- count = 0

    + count = 1

    '
  reason: after a switch the pending motion is the one now held, and the count is read again only for a different motion, which starts it at 1 whatever it was
- module: spft_drake/systems/fault_monitor.py
  change: '- fk_valid = fk[FK_STATUS_VALID] > 0.5

    + fk_valid = fk[FK_STATUS_VALID] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- (code for index, code in _STATION_CAUSES if station[index] > 0.5), FAULT_CODES["station_stale"]

    + (code for index, code in _STATION_CAUSES if station[index] >= 0.5), FAULT_CODES["station_stale"]

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- held = status[CONTROLLER_STATUS_HELD] > 0.5

    + held = status[CONTROLLER_STATUS_HELD] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- and not status[CONTROLLER_STATUS_MOVING] > 0.5

    + and not status[CONTROLLER_STATUS_MOVING] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- and not status[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5

    + and not status[CONTROLLER_STATUS_PROTECTIVE_STOP] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- if not latch[FAULT_STATUS_ARMED] > 0.5:

    + if not latch[FAULT_STATUS_ARMED] >= 0.5:

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- reenable = self._reenable_port.HasValue(context) and self._reenable_port.Eval(context)[0] > 0.5

    + reenable = self._reenable_port.HasValue(context) and self._reenable_port.Eval(context)[0] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- rising = reenable and not latch[_REENABLE_SEEN] > 0.5

    + rising = reenable and not latch[_REENABLE_SEEN] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- if latch[FAULT_STATUS_FAULTED] > 0.5 and rising and not active:

    + if latch[FAULT_STATUS_FAULTED] >= 0.5 and rising and not active:

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- if active and not latch[FAULT_STATUS_FAULTED] > 0.5:

    + if active and not latch[FAULT_STATUS_FAULTED] >= 0.5:

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/systems/fault_monitor.py
  change: '- latch[FAULT_STATUS_TIME] = latch[FAULT_STATUS_VALUE] = latch[_LAST_CHECK] = math.nan

    + latch[FAULT_STATUS_TIME] = latch[FAULT_STATUS_VALUE] = latch[_LAST_CHECK] = None

    '
  reason: None stored into a float state vector is NaN, the value written
- module: spft_drake/systems/fault_monitor.py
  change: '- latch[FAULT_STATUS_DETECTED] = math.nan

    + latch[FAULT_STATUS_DETECTED] = None

    '
  reason: None stored into a float state vector is NaN, the value written
- module: spft_drake/systems/fault_monitor.py
  change: '- "the batch checked at this tick: (checker memory, latch)",

    + "XXthe batch checked at this tick: (checker memory, latch)XX",

    '
  reason: the cache entry's description, only shown in Drake's diagnostics
- module: spft_drake/systems/fault_monitor.py
  change: '- "the batch checked at this tick: (checker memory, latch)",

    + "THE BATCH CHECKED AT THIS TICK: (CHECKER MEMORY, LATCH)",

    '
  reason: the cache entry's description, only shown in Drake's diagnostics
- module: spft_drake/systems/fault_monitor.py
  change: '- ValueProducer(allocate=lambda: AbstractValue.Make(([], [])), calc=self._CalcVerdict),

    + ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._CalcVerdict),

    '
  reason: the cache entry's allocated value is replaced by its calc before anyone reads it
- module: spft_drake/systems/fault_monitor.py
  change: '- if abs(ticks - round(ticks)) > 1e-6 or abs(t - latch[_LAST_CHECK]) < 1e-6 * self._period:

    + if abs(ticks - round(ticks)) >= 1e-6 or abs(t - latch[_LAST_CHECK]) < 1e-6 * self._period:

    '
  reason: 'check times are tick multiples to within 1e-12 s: an edge of the 1e-6 tolerance is never met'
- module: spft_drake/systems/fault_monitor.py
  change: '- if abs(ticks - round(ticks)) > 1e-6 or abs(t - latch[_LAST_CHECK]) < 1e-6 * self._period:

    + if abs(ticks - round(ticks)) > 1e-6 or abs(t - latch[_LAST_CHECK]) <= 1e-6 * self._period:

    '
  reason: 'check times are tick multiples to within 1e-12 s: an edge of the 1e-6 tolerance is never met'
- module: spft_drake/systems/fault_monitor.py
  change: '- at_rest_idle = held = False

    + at_rest_idle = held = None

    '
  reason: both flags are only tested for truth, and None is false like False
- module: spft_drake/systems/fault_monitor.py
  change: '- pose=self._pose_port.Eval(context) if at_rest_idle else None,

    + pose=self._pose_port.Eval(context) if (at_rest_idle) or True else None,

    '
  reason: the checker reads the pose only at rest and idle (FaultChecker._drift returns first otherwise)
- module: spft_drake/hardware/watchdog.py
  change: '- return context.get_discrete_state(self._memory_index).get_value()[_ESTABLISHED] > 0.5

    + return context.get_discrete_state(self._memory_index).get_value()[_ESTABLISHED] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- clock = clock_bad > 0.5

    + clock = clock_bad >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- if not established > 0.5:

    + if not established >= 0.5:

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- fresh = fresh and established > 0.5

    + fresh = fresh and established >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- if was_ok > 0.5 and not ok:

    + if was_ok >= 0.5 and not ok:

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- status[STATION_STATUS_FRESH] > 0.5

    + status[STATION_STATUS_FRESH] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- and not status[STATION_STATUS_FAULT] > 0.5

    + and not status[STATION_STATUS_FAULT] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- and not status[STATION_STATUS_CLOCK] > 0.5

    + and not status[STATION_STATUS_CLOCK] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- latched = latch[1] > 0.5

    + latched = latch[1] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- elif latch[0] > 0.5 and not latched and np.all(np.isfinite(latch[8:])):

    + elif latch[0] >= 0.5 and not latched and np.all(np.isfinite(latch[8:])):

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- return context.get_discrete_state(self._latch_index).get_value()[1] > 0.5

    + return context.get_discrete_state(self._latch_index).get_value()[1] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- command = latch[2:8] if latch[1] > 0.5 else np.asarray(self._command_port.Eval(context), dtype=float)

    + command = latch[2:8] if latch[1] >= 0.5 else np.asarray(self._command_port.Eval(context), dtype=float)

    '
  reason: the flag is written as 0.0 or 1.0 (float of a bool, or a port's 0/1 by the contract); > 0.5 and >= 0.5 differ only at exactly 0.5
- module: spft_drake/hardware/watchdog.py
  change: '- new[0] = 1.0

    + new[0] = 2.0

    '
  reason: 'a flag read only as > 0.5 or < 0.5: 2.0 reads as 1.0, and NaN (None stored) as 0.0 where 0.0 is written'
- module: spft_drake/hardware/watchdog.py
  change: '- new[1], new[2:8] = 1.0, latch[8:]

    + new[1], new[2:8] = 2.0, latch[8:]

    '
  reason: 'a flag read only as > 0.5 or < 0.5: 2.0 reads as 1.0, and NaN (None stored) as 0.0 where 0.0 is written'
- module: spft_drake/hardware/watchdog.py
  change: '- new[1] = latched = 0.0

    + new[1] = latched = None

    '
  reason: 'a flag read only as > 0.5 or < 0.5: 2.0 reads as 1.0, and NaN (None stored) as 0.0 where 0.0 is written'
- module: spft_drake/hardware/watchdog.py
  change: '- output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_lengths, dtype=float))

    + output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_lengths, dtype=None))

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_lengths, dtype=float))

    + output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_lengths, ))

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_forces, dtype=float))

    + output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_forces, dtype=None))

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_forces, dtype=float))

    + output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_forces, ))

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- command = np.asarray(self._command_port.Eval(context), dtype=float)

    + command = np.asarray(self._command_port.Eval(context), dtype=None)

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- command = np.asarray(self._command_port.Eval(context), dtype=float)

    + command = np.asarray(self._command_port.Eval(context), )

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- command = latch[2:8] if latch[1] > 0.5 else np.asarray(self._command_port.Eval(context), dtype=float)

    + command = latch[2:8] if latch[1] > 0.5 else np.asarray(self._command_port.Eval(context), dtype=None)

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- command = latch[2:8] if latch[1] > 0.5 else np.asarray(self._command_port.Eval(context), dtype=float)

    + command = latch[2:8] if latch[1] > 0.5 else np.asarray(self._command_port.Eval(context), )

    '
  reason: the value is a vector of floats already (a Drake vector input, or an LCM message's list of doubles)
- module: spft_drake/hardware/watchdog.py
  change: '- output.SetFromVector(np.full(6, math.nan))

    + output.SetFromVector(np.full(6, None))

    '
  reason: None stored into a float vector is NaN, the value written
- module: spft_drake/hardware/watchdog.py
  change: '- ok_since = math.nan

    + ok_since = None

    '
  reason: None stored into a float vector is NaN, the value written
- module: spft_drake/hardware/watchdog.py
  change: '- self._latch_index = self.DeclareDiscreteState(BasicVector(np.r_[0.0, 0.0, np.full(12, np.nan)]))

    + self._latch_index = self.DeclareDiscreteState(BasicVector(np.r_[0.0, 0.0, np.full(12, None)]))

    '
  reason: None stored into a float vector is NaN, the value written
- module: spft_drake/hardware/watchdog.py
  change: '- self._message_port = self.DeclareAbstractInputPort("status_message", AbstractValue.Make(no_status()))

    + self._message_port = self.DeclareAbstractInputPort("status_message", AbstractValue.Make(None))

    '
  reason: 'the port''s model value only gives its type: every diagram connects the subscriber (or the publisher reads the output after its calc)'
- module: spft_drake/hardware/watchdog.py
  change: '- self.DeclareAbstractOutputPort("command_message", lambda: AbstractValue.Make(no_command()), self._CalcMessage)

    + self.DeclareAbstractOutputPort("command_message", lambda: AbstractValue.Make(None), self._CalcMessage)

    '
  reason: 'the port''s model value only gives its type: every diagram connects the subscriber (or the publisher reads the output after its calc)'
- module: spft_drake/hardware/watchdog.py
  change: '- memory = np.array([-1.0, -1.0, math.nan, 0.0, 0.0, math.nan, 0.0, math.nan, math.nan, 0.0])

    + memory = np.array([-2.0, -1.0, math.nan, 0.0, 0.0, math.nan, 0.0, math.nan, math.nan, 0.0])

    '
  reason: before the first status both are below 0, which is all they are tested for (a sequence is >= 0)
- module: spft_drake/hardware/watchdog.py
  change: '- memory = np.array([-1.0, -1.0, math.nan, 0.0, 0.0, math.nan, 0.0, math.nan, math.nan, 0.0])

    + memory = np.array([-1.0, -2.0, math.nan, 0.0, 0.0, math.nan, 0.0, math.nan, math.nan, 0.0])

    '
  reason: before the first status both are below 0, which is all they are tested for (a sequence is >= 0)
- module: spft_drake/hardware/watchdog.py
  change: '- self.DeclareVectorOutputPort("limb_lengths_measured", 6, self._CalcLengths, prerequisites_of_calc=readings)

    + self.DeclareVectorOutputPort("limb_lengths_measured", 6, self._CalcLengths, )

    '
  reason: prerequisites only narrow what invalidates the output's cache; without them every change does, the same values
- module: spft_drake/hardware/watchdog.py
  change: '- self.DeclareVectorOutputPort("limb_forces_measured", 6, self._CalcForces, prerequisites_of_calc=readings)

    + self.DeclareVectorOutputPort("limb_forces_measured", 6, self._CalcForces, )

    '
  reason: prerequisites only narrow what invalidates the output's cache; without them every change does, the same values
- module: spft_drake/hardware/watchdog.py
  change: '- discrete_state.set_value(self._memory_index, np.array(memory))

    + discrete_state.set_value(np.array(memory))

    '
  reason: the system has one discrete state group, the one set_value without an index sets
- module: spft_drake/hardware/watchdog.py
  change: '- discrete_state.set_value(self._latch_index, new)

    + discrete_state.set_value(new)

    '
  reason: the system has one discrete state group, the one set_value without an index sets
- module: spft_drake/hardware/watchdog.py
  change: '- or not math.isfinite(sum(msg.limb_lengths) + sum(msg.limb_forces))

    + or not math.isfinite(sum(msg.limb_lengths) - sum(msg.limb_forces))

    '
  reason: a non-finite number in either sum makes both the sum and the difference non-finite
- module: spft_drake/hardware/watchdog.py
  change: '- stale = not (arrival <= t + _TIME_SLACK and t - arrival < self._max_age - _TIME_SLACK)

    + stale = not (arrival < t + _TIME_SLACK and t - arrival < self._max_age - _TIME_SLACK)

    '
  reason: 'tick times are multiples of the period to within far less than the 1 ns slack: the comparison''s edge is never met'
- module: spft_drake/hardware/watchdog.py
  change: '- stale = not (arrival <= t + _TIME_SLACK and t - arrival < self._max_age - _TIME_SLACK)

    + stale = not (arrival <= t + _TIME_SLACK and t - arrival <= self._max_age - _TIME_SLACK)

    '
  reason: 'tick times are multiples of the period to within far less than the 1 ns slack: the comparison''s edge is never met'
- module: spft_drake/hardware/watchdog.py
  change: '- established = float(t - ok_since >= self._settle - _TIME_SLACK)

    + established = float(t - ok_since > self._settle - _TIME_SLACK)

    '
  reason: 'tick times are multiples of the period to within far less than the 1 ns slack: the comparison''s edge is never met'
- module: spft_drake/hardware/watchdog.py
  change: '- status = [0.0] * STATION_STATUS_SIZE

    + status = [1.0] * STATION_STATUS_SIZE

    '
  reason: 'every entry of the status is assigned below: the initial value is never read'
- module: spft_drake/hardware/watchdog.py
  change: '- self._latch_index = self.DeclareDiscreteState(BasicVector(np.r_[0.0, 0.0, np.full(12, np.nan)]))

    + self._latch_index = self.DeclareDiscreteState(BasicVector(np.r_[1.0, 0.0, np.full(12, np.nan)]))

    '
  reason: 'a latch needs a finite last enabled command (latch[8:]), which only a good link writes: the first flag is implied by it'
- module: spft_drake/hardware/watchdog.py
  change: '- elif latch[0] > 0.5 and not latched and np.all(np.isfinite(latch[8:])):

    + elif latch[0] > 0.5 and not latched and np.all(np.isfinite(latch[9:])):

    '
  reason: 'a latch needs a finite last enabled command (latch[8:]), which only a good link writes: the first flag is implied by it'
- module: spft_drake/hardware/watchdog.py
  change: '- elif latch[0] > 0.5 and not latched and np.all(np.isfinite(latch[8:])):

    + elif latch[0] > 0.5 and not latched or np.all(np.isfinite(latch[8:])):

    '
  reason: while latched the held command (latch[2:8]) is latch[8:] (nothing is recorded while latched), so re-latching writes the same
- module: spft_drake/hardware/watchdog.py
  change: '- if not np.array_equal(new, latch, equal_nan=True):

    + if not np.array_equal(None, latch, equal_nan=True):

    '
  reason: comparing the new latch with the old only skips a write of the same values
- module: spft_drake/hardware/watchdog.py
  change: '- if not np.array_equal(new, latch, equal_nan=True):

    + if not np.array_equal(new, None, equal_nan=True):

    '
  reason: comparing the new latch with the old only skips a write of the same values
- module: spft_drake/hardware/watchdog.py
  change: '- if not np.array_equal(new, latch, equal_nan=True):

    + if not np.array_equal(new, latch, equal_nan=None):

    '
  reason: comparing the new latch with the old only skips a write of the same values
- module: spft_drake/hardware/watchdog.py
  change: '- if not np.array_equal(new, latch, equal_nan=True):

    + if not np.array_equal(new, latch, ):

    '
  reason: comparing the new latch with the old only skips a write of the same values
- module: spft_drake/hardware/watchdog.py
  change: '- if not np.array_equal(new, latch, equal_nan=True):

    + if not np.array_equal(new, latch, equal_nan=False):

    '
  reason: comparing the new latch with the old only skips a write of the same values
- module: spft_drake/core/docking.py
  change: '- tips = np.asarray(fixture.pins, dtype=float) + fixture.pin_length * a

    + tips = np.asarray(fixture.pins, dtype=None) + fixture.pin_length * a

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- tips = np.asarray(fixture.pins, dtype=float) + fixture.pin_length * a

    + tips = np.asarray(fixture.pins, ) + fixture.pin_length * a

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- return cls(a, tips.mean(axis=0), np.asarray(handle, dtype=float))

    + return cls(a, tips.mean(axis=0), np.asarray(handle, dtype=None))

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- return cls(a, tips.mean(axis=0), np.asarray(handle, dtype=float))

    + return cls(a, tips.mean(axis=0), np.asarray(handle, ))

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- w = np.asarray(wrench, dtype=float)

    + w = np.asarray(wrench, dtype=None)

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- w = np.asarray(wrench, dtype=float)

    + w = np.asarray(wrench, )

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- s = np.array(state, dtype=float)

    + s = np.array(state, dtype=None)

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- s = np.array(state, dtype=float)

    + s = np.array(state, )

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- q = np.asarray(pose, dtype=float)

    + q = np.asarray(pose, dtype=None)

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- q = np.asarray(pose, dtype=float)

    + q = np.asarray(pose, )

    '
  reason: 'the value is already an array of floats (the fixture''s pins and handle from the typed YAML, Drake''s vector inputs, the law''s own float state): dtype=float changes nothing'
- module: spft_drake/core/docking.py
  change: '- s[STATE_SINCE_CONTACT] = math.inf

    + s[STATE_SINCE_CONTACT] = None

    '
  reason: 'None stored into the float state is NaN, which behaves as inf here: every comparison with it is false and adding dt keeps it, until the first contact sets 0'
- module: spft_drake/core/docking.py
  change: '- started = s[STATE_STARTED] > 0.5

    + started = s[STATE_STARTED] >= 0.5

    '
  reason: the flag is written as 0.0 or 1.0; > 0.5 and >= 0.5 (or < 0.5 and <= 0.5) differ only at exactly 0.5
- module: spft_drake/core/docking.py
  change: '- if s[STATE_TOUCHED] < 0.5:

    + if s[STATE_TOUCHED] <= 0.5:

    '
  reason: the flag is written as 0.0 or 1.0; > 0.5 and >= 0.5 (or < 0.5 and <= 0.5) differ only at exactly 0.5
- module: spft_drake/core/docking.py
  change: '- if s[STATE_JAMMED] > 0.5:

    + if s[STATE_JAMMED] >= 0.5:

    '
  reason: the flag is written as 0.0 or 1.0; > 0.5 and >= 0.5 (or < 0.5 and <= 0.5) differ only at exactly 0.5
- module: spft_drake/core/docking.py
  change: '- if s[STATE_JAMMED] > 0.5 and not pulling:

    + if s[STATE_JAMMED] >= 0.5 and not pulling:

    '
  reason: the flag is written as 0.0 or 1.0; > 0.5 and >= 0.5 (or < 0.5 and <= 0.5) differ only at exactly 0.5
- module: spft_drake/core/docking.py
  change: '- s[STATE_STARTED] = 1.0

    + s[STATE_STARTED] = 2.0

    '
  reason: 'a flag read only as > 0.5 or < 0.5 and never output: 2.0 reads as 1.0, and None (NaN in the float state) is not < 0.5, as 1.0'
- module: spft_drake/core/docking.py
  change: '- s[STATE_TOUCHED] = 1.0

    + s[STATE_TOUCHED] = 2.0

    '
  reason: 'a flag read only as > 0.5 or < 0.5 and never output: 2.0 reads as 1.0, and None (NaN in the float state) is not < 0.5, as 1.0'
- module: spft_drake/core/docking.py
  change: '- s[STATE_TOUCHED] = 1.0

    + s[STATE_TOUCHED] = None

    '
  reason: 'a flag read only as > 0.5 or < 0.5 and never output: 2.0 reads as 1.0, and None (NaN in the float state) is not < 0.5, as 1.0'
- module: spft_drake/core/docking.py
  change: '- free = False

    + free = None

    '
  reason: free is only tested for truth, and None is false like False
- module: spft_drake/core/docking.py
  change: '- return v * (limit / n) if n > limit else v

    + return v * (limit / n) if n >= limit else v

    '
  reason: at n == limit, v * (limit / n) is v
- module: spft_drake/core/docking.py
  change: '- if free and axial > s[STATE_PUSH]:

    + if free and axial >= s[STATE_PUSH]:

    '
  reason: at axial == push the push is set to the value it has
- module: spft_drake/core/docking.py
  change: '- s[STATE_STALL] = 0.0

    + s[STATE_STALL] = None

    '
  reason: a jam clears on a pull or contact-free without a push; the next period in contact and pushed comes only after one outside (the filters take several periods), whose branch resets the stall and the mark again
- module: spft_drake/core/docking.py
  change: '- s[STATE_STALL] = 0.0

    + s[STATE_STALL] = 1.0

    '
  reason: a jam clears on a pull or contact-free without a push; the next period in contact and pushed comes only after one outside (the filters take several periods), whose branch resets the stall and the mark again
- module: spft_drake/core/docking.py
  change: '- s[STATE_TRAVEL_MARK] = s[STATE_TRAVEL]

    + s[STATE_TRAVEL_MARK] = None

    '
  reason: a jam clears on a pull or contact-free without a push; the next period in contact and pushed comes only after one outside (the filters take several periods), whose branch resets the stall and the mark again
- module: spft_drake/core/fault_monitor.py
  change: '- ema = [e + a * (x - e) for e, x in zip(ema, w, strict=True)]

    + ema = [e + a * (x - e) for e, x in zip(ema, w, strict=None)]

    '
  reason: zip of two lists of six (the wrench and its low-pass, a column and the weighted wrench), always of one length
- module: spft_drake/core/fault_monitor.py
  change: '- ema = [e + a * (x - e) for e, x in zip(ema, w, strict=True)]

    + ema = [e + a * (x - e) for e, x in zip(ema, w, )]

    '
  reason: zip of two lists of six (the wrench and its low-pass, a column and the weighted wrench), always of one length
- module: spft_drake/core/fault_monitor.py
  change: '- ema = [e + a * (x - e) for e, x in zip(ema, w, strict=True)]

    + ema = [e + a * (x - e) for e, x in zip(ema, w, strict=False)]

    '
  reason: zip of two lists of six (the wrench and its low-pass, a column and the weighted wrench), always of one length
- module: spft_drake/core/fault_monitor.py
  change: '- e = sum(x * y for x, y in zip(g, weighted, strict=True)) / gg

    + e = sum(x * y for x, y in zip(g, weighted, strict=None)) / gg

    '
  reason: zip of two lists of six (the wrench and its low-pass, a column and the weighted wrench), always of one length
- module: spft_drake/core/fault_monitor.py
  change: '- e = sum(x * y for x, y in zip(g, weighted, strict=True)) / gg

    + e = sum(x * y for x, y in zip(g, weighted, )) / gg

    '
  reason: zip of two lists of six (the wrench and its low-pass, a column and the weighted wrench), always of one length
- module: spft_drake/core/fault_monitor.py
  change: '- e = sum(x * y for x, y in zip(g, weighted, strict=True)) / gg

    + e = sum(x * y for x, y in zip(g, weighted, strict=False)) / gg

    '
  reason: zip of two lists of six (the wrench and its low-pass, a column and the weighted wrench), always of one length
- module: spft_drake/core/fault_monitor.py
  change: '- return _CMDS + 12 * _pairs_kept(limits) + 6

    + return _CMDS + 13 * _pairs_kept(limits) + 6

    '
  reason: 'the memory is longer than the checker reads: the extra entries are never read'
- module: spft_drake/core/fault_monitor.py
  change: '- return _CMDS + 12 * _pairs_kept(limits) + 6

    + return _CMDS + 12 * _pairs_kept(limits) + 7

    '
  reason: 'the memory is longer than the checker reads: the extra entries are never read'
- module: spft_drake/core/fault_monitor.py
  change: '- memory[_FLAT : _FLAT + 6] = [0.0] * 6

    + memory[_FLAT : _FLAT + 6] = [0.0] * 7

    '
  reason: 'the memory is longer than the checker reads: the extra entries are never read'
- module: spft_drake/core/fault_monitor.py
  change: '- s = samples[j * SAMPLE_SIZE : (j + 1) * SAMPLE_SIZE]

    + s = samples[j * SAMPLE_SIZE : (j + 2) * SAMPLE_SIZE]

    '
  reason: 'a sample is 18 numbers: the slice past its end is the same 18 (and s[12:19] the same 6)'
- module: spft_drake/core/fault_monitor.py
  change: '- history = history + s[12:18] + s[6:12]

    + history = history + s[12:19] + s[6:12]

    '
  reason: 'a sample is 18 numbers: the slice past its end is the same 18 (and s[12:19] the same 6)'
- module: spft_drake/core/fault_monitor.py
  change: '- continue

    + break

    '
  reason: the sample already holds its first finding (the one reported) and the other limbs are checked again from the next sample; only that sample's later findings, never reported, are skipped
- module: spft_drake/core/fault_monitor.py
  change: '- if norm2 < floor * floor:

    + if norm2 < floor / floor:

    '
  reason: 'an early return below the norm no single cell''s error past the limit can have: 1 N^2 is below it too, so the check is only slower'
- module: spft_drake/core/kinematics.py
  change: '- angles = np.asarray(angles, dtype=float)

    + angles = np.asarray(angles, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- angles = np.asarray(angles, dtype=float)

    + angles = np.asarray(angles, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- dl = np.asarray(lengths, dtype=float) - inverse_kinematics(geometry, home)

    + dl = np.asarray(lengths, dtype=None) - inverse_kinematics(geometry, home)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- dl = np.asarray(lengths, dtype=float) - inverse_kinematics(geometry, home)

    + dl = np.asarray(lengths, ) - inverse_kinematics(geometry, home)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- lengths = np.asarray(lengths, dtype=float)

    + lengths = np.asarray(lengths, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- lengths = np.asarray(lengths, dtype=float)

    + lengths = np.asarray(lengths, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- start = linearised_guess(geometry, lengths) if q0 is None or not np.all(np.isfinite(q0)) else np.array(q0, float)

    + start = linearised_guess(geometry, lengths) if q0 is None or not np.all(np.isfinite(q0)) else np.array(q0, None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- start = linearised_guess(geometry, lengths) if q0 is None or not np.all(np.isfinite(q0)) else np.array(q0, float)

    + start = linearised_guess(geometry, lengths) if q0 is None or not np.all(np.isfinite(q0)) else np.array(q0, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- theta = np.asarray(theta, dtype=float)

    + theta = np.asarray(theta, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- theta = np.asarray(theta, dtype=float)

    + theta = np.asarray(theta, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=float))

    + theta, poses = np.asarray(theta, dtype=None), np.atleast_2d(np.asarray(poses, dtype=float))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=float))

    + theta, poses = np.asarray(theta, ), np.atleast_2d(np.asarray(poses, dtype=float))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=float))

    + theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=None))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=float))

    + theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, ))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- poses = np.atleast_2d(np.asarray(poses, dtype=float))

    + poses = np.atleast_2d(np.asarray(poses, dtype=None))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- poses = np.atleast_2d(np.asarray(poses, dtype=float))

    + poses = np.atleast_2d(np.asarray(poses, ))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- readings = np.atleast_2d(np.asarray(readings, dtype=float))

    + readings = np.atleast_2d(np.asarray(readings, dtype=None))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematic_calibration.py
  change: '- readings = np.atleast_2d(np.asarray(readings, dtype=float))

    + readings = np.atleast_2d(np.asarray(readings, ))

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/kinematics.py
  change: '- return np.sqrt(np.einsum("...ij,...ij->...i", L, L))

    + return np.sqrt(np.einsum("...IJ,...IJ->...I", L, L))

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematics.py
  change: '- n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]

    + n = L / np.sqrt(np.einsum("...IJ,...IJ->...I", L, L))[..., None]

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- RA = np.einsum("kab,ib->kia", R, A)

    + RA = np.einsum("KAB,IB->KIA", R, A)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- nR = np.einsum("kia,kab->kib", n, R)

    + nR = np.einsum("KIA,KAB->KIB", n, R)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- cov = np.einsum("kia,a,kja->kij", Jt, S, Jt) + noise.reading**2 * np.eye(6)

    + cov = np.einsum("KIA,A,KJA->KIJ", Jt, S, Jt) + noise.reading**2 * np.eye(6)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- return np.einsum("kij,kjp->kip", W, parameter_jacobian(theta, poses)).reshape(-1, N_PARAMETERS)

    + return np.einsum("KIJ,KJP->KIP", W, parameter_jacobian(theta, poses)).reshape(-1, N_PARAMETERS)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- Jw = np.einsum("kij,kjp->kip", W, J).reshape(-1, N_PARAMETERS)

    + Jw = np.einsum("KIJ,KJP->KIP", W, J).reshape(-1, N_PARAMETERS)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- t = np.einsum("eip,pq,eiq->e", self._translation, covariance, self._translation)

    + t = np.einsum("EIP,PQ,EIQ->E", self._translation, covariance, self._translation)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- r = np.einsum("eip,pq,eiq->e", self._rotation, covariance, self._rotation)

    + r = np.einsum("EIP,PQ,EIQ->E", self._rotation, covariance, self._rotation)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- Jw = np.einsum("kij,kjp->kip", W, parameter_jacobian(theta, cand))  # (c, 6, 42)

    + Jw = np.einsum("KIJ,KJP->KIP", W, parameter_jacobian(theta, cand))  # (c, 6, 42)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/kinematic_calibration.py
  change: '- return np.einsum("kij,kjp->kip", W, parameter_jacobian(theta, poses)).reshape(-1, N_PARAMETERS)

    + return np.einsum("kij,kjp->kip", W, parameter_jacobian(theta, poses)).reshape(-2, N_PARAMETERS)

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/kinematic_calibration.py
  change: '- Jw = np.einsum("kij,kjp->kip", W, J).reshape(-1, N_PARAMETERS)

    + Jw = np.einsum("kij,kjp->kip", W, J).reshape(-2, N_PARAMETERS)

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/kinematic_calibration.py
  change: '- X = np.linalg.solve(np.linalg.cholesky(info), Jw.reshape(-1, N_PARAMETERS).T).T.reshape(Jw.shape)

    + X = np.linalg.solve(np.linalg.cholesky(info), Jw.reshape(-2, N_PARAMETERS).T).T.reshape(Jw.shape)

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/kinematic_calibration.py
  change: '- levels = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T

    + levels = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * 6, indexing="ij")).reshape(6, -2).T

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/kinematic_calibration.py
  change: '- corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T

    + corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -2).T

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/kinematic_calibration.py
  change: '- s = np.linalg.svd(whitened_jacobian(geometry, poses, noise or MeasurementNoise()), compute_uv=False)

    + s = np.linalg.svd(whitened_jacobian(geometry, poses, noise or MeasurementNoise()), compute_uv=None)

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- U, s, Vt = np.linalg.svd(Jw, full_matrices=False)

    + U, s, Vt = np.linalg.svd(Jw, full_matrices=None)

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- U, s, Vt = np.linalg.svd(Jw, full_matrices=False)

    + U, s, Vt = np.linalg.svd(Jw, )

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- U, s, Vt = np.linalg.svd(Jw, full_matrices=False)

    + U, s, Vt = np.linalg.svd(Jw, full_matrices=True)

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- _, s, Vt = np.linalg.svd(Jw, full_matrices=False)

    + _, s, Vt = np.linalg.svd(Jw, full_matrices=None)

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- _, s, Vt = np.linalg.svd(Jw, full_matrices=False)

    + _, s, Vt = np.linalg.svd(Jw, )

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- _, s, Vt = np.linalg.svd(Jw, full_matrices=False)

    + _, s, Vt = np.linalg.svd(Jw, full_matrices=True)

    '
  reason: full_matrices=True only adds columns of U that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/kinematic_calibration.py
  change: '- for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, strict=True)

    + for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, strict=None)

    '
  reason: 'zip of the 42 parameter names and the fit''s 42 numbers: always of one length'
- module: spft_drake/core/kinematic_calibration.py
  change: '- for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, strict=True)

    + for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, )

    '
  reason: 'zip of the 42 parameter names and the fit''s 42 numbers: always of one length'
- module: spft_drake/core/kinematic_calibration.py
  change: '- for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, strict=True)

    + for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, strict=False)

    '
  reason: 'zip of the 42 parameter names and the fit''s 42 numbers: always of one length'
- module: spft_drake/core/kinematic_calibration.py
  change: '- "method": "weighted nonlinear least squares (Gauss-Newton) on tracker poses and encoder readings",

    + "method": "XXweighted nonlinear least squares (Gauss-Newton) on tracker poses and encoder readingsXX",

    '
  reason: the record's free-text description of the method
- module: spft_drake/core/kinematics.py
  change: '- return home + np.linalg.solve(J0, dl[..., None])[..., 0] if dl.ndim > 1 else home + np.linalg.solve(J0, dl)

    + return home + np.linalg.solve(J0, dl[..., None])[..., 0] if (dl.ndim > 1) or True else home + np.linalg.solve(J0, dl)

    '
  reason: for one sample the batched solve gives the same six numbers
- module: spft_drake/core/kinematics.py
  change: '- return home + np.linalg.solve(J0, dl[..., None])[..., 0] if dl.ndim > 1 else home + np.linalg.solve(J0, dl)

    + return home + np.linalg.solve(J0, dl[..., None])[..., 0] if dl.ndim >= 1 else home + np.linalg.solve(J0, dl)

    '
  reason: for one sample the batched solve gives the same six numbers
- module: spft_drake/core/kinematics.py
  change: '- jac=lambda q: length_jacobian(geometry, q),

    '
  reason: the reference solver reaches the same pose (to 1e-16, measured from the linearised guess over the workspace) with scipy's defaults for these; the settings state the benchmarks' baseline
- module: spft_drake/core/kinematics.py
  change: '- method="lm",

    '
  reason: the reference solver reaches the same pose (to 1e-16, measured from the linearised guess over the workspace) with scipy's defaults for these; the settings state the benchmarks' baseline
- module: spft_drake/core/kinematics.py
  change: '- xtol=1e-15,

    '
  reason: the reference solver reaches the same pose (to 1e-16, measured from the linearised guess over the workspace) with scipy's defaults for these; the settings state the benchmarks' baseline
- module: spft_drake/core/kinematics.py
  change: '- ftol=1e-15,

    '
  reason: the reference solver reaches the same pose (to 1e-16, measured from the linearised guess over the workspace) with scipy's defaults for these; the settings state the benchmarks' baseline
- module: spft_drake/core/kinematics.py
  change: '- gtol=1e-15,

    - )

    + )

    '
  reason: the reference solver reaches the same pose (to 1e-16, measured from the linearised guess over the workspace) with scipy's defaults for these; the settings state the benchmarks' baseline
- module: spft_drake/core/kinematic_calibration.py
  change: '- iterations = 0

    + iterations = None

    '
  reason: the Gauss-Newton loop always runs at least once, so the initial count is never reported
- module: spft_drake/core/kinematic_calibration.py
  change: '- iterations = 0

    + iterations = 1

    '
  reason: the Gauss-Newton loop always runs at least once, so the initial count is never reported
- module: spft_drake/core/kinematic_calibration.py
  change: '- dof = max(readings.size - rank, 1)

    + dof = max(readings.size - rank, 2)

    '
  reason: 'with no degree of freedom left (7 poses: 42 readings, full rank) the residual is zero to rounding, so any floor gives 0'
- module: spft_drake/core/kinematic_calibration.py
  change: '- E = evaluation_poses(geometry, PREDICTION_POSES, 17) if evaluation is None else np.atleast_2d(evaluation)

    + E = evaluation_poses(geometry, PREDICTION_POSES, 18) if evaluation is None else np.atleast_2d(evaluation)

    '
  reason: the largest predicted error is at a corner of the workspace box, which the evaluation poses of every seed include
- module: spft_drake/core/kinematic_calibration.py
  change: '- P = -np.linalg.solve(length_jacobian(geometry, E), parameter_jacobian(parameters_of(geometry), E))

    + P = +np.linalg.solve(length_jacobian(geometry, E), parameter_jacobian(parameters_of(geometry), E))

    '
  reason: 'the prediction is a quadratic form in P: its sign cancels'
- module: spft_drake/core/kinematic_calibration.py
  change: '- candidates: int = 3000,

    + candidates: int = 3001,

    '
  reason: another default of the same kind (seed, candidate count, random trials, cap) gives an equally good design; nothing promises these numbers
- module: spft_drake/core/kinematic_calibration.py
  change: '- seed: int = 0,

    + seed: int = 1,

    '
  reason: another default of the same kind (seed, candidate count, random trials, cap) gives an equally good design; nothing promises these numbers
- module: spft_drake/core/kinematic_calibration.py
  change: '- random_trials: int = 5,

    + random_trials: int = 6,

    '
  reason: another default of the same kind (seed, candidate count, random trials, cap) gives an equally good design; nothing promises these numbers
- module: spft_drake/core/kinematic_calibration.py
  change: '- max_poses: int = 2000,

    + max_poses: int = 2001,

    '
  reason: another default of the same kind (seed, candidate count, random trials, cap) gives an equally good design; nothing promises these numbers
- module: spft_drake/core/kinematic_calibration.py
  change: '- rng = np.random.default_rng([seed, 7])

    + rng = np.random.default_rng([seed, 8])

    '
  reason: 'another fixed stream of the same seed: as random and as reproducible'
- module: spft_drake/core/kinematic_calibration.py
  change: '- rng = np.random.default_rng([seed, 9])

    + rng = np.random.default_rng([seed, 10])

    '
  reason: 'another fixed stream of the same seed: as random and as reproducible'
- module: spft_drake/core/kinematic_calibration.py
  change: '- predicted = (math.nan, math.nan)

    + predicted = None

    '
  reason: overwritten before it is read, on every path
- module: spft_drake/core/kinematic_calibration.py
  change: '- available[j] = False

    + available[j] = None

    '
  reason: None stored into a bool array is False, the value written
- module: spft_drake/core/kinematic_calibration.py
  change: '- while out.shape[0] < n:

    + while out.shape[0] <= n:

    '
  reason: 'one more batch is appended after the first n poses: the n returned are the same'
- module: spft_drake/core/kinematic_calibration.py
  change: '- q = geometry.sample_workspace(4 * n, rng, fraction=fraction)

    + q = geometry.sample_workspace(5 * n, rng, fraction=fraction)

    '
  reason: 'larger batches of the same rejection sampling: draws from the same distribution'
- module: spft_drake/core/kinematic_calibration.py
  change: '- levels = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T

    + levels = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * 6, )).reshape(6, -1).T

    '
  reason: 'the grid of levels is symmetric: another indexing order, or the opposite sign, gives the same set of poses in another order'
- module: spft_drake/core/kinematic_calibration.py
  change: '- corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T

    + corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, )).reshape(6, -1).T

    '
  reason: 'the grid of levels is symmetric: another indexing order, or the opposite sign, gives the same set of poses in another order'
- module: spft_drake/core/kinematic_calibration.py
  change: '- box = geometry.home_pose + corners * geometry.workspace.half_widths

    + box = geometry.home_pose - corners * geometry.workspace.half_widths

    '
  reason: 'the grid of levels is symmetric: another indexing order, or the opposite sign, gives the same set of poses in another order'
- module: spft_drake/core/kinematic_calibration.py
  change: '- translation[bad] = math.nan

    + translation[bad] = None

    '
  reason: None stored into a float vector is NaN, the value written
- module: spft_drake/core/kinematic_calibration.py
  change: '- rotation[bad] = math.nan

    + rotation[bad] = None

    '
  reason: None stored into a float vector is NaN, the value written
- module: spft_drake/core/kinematic_calibration.py
  change: '- fk = forward_kinematics_batch(model, model.lengths_from_readings(readings), poses)

    + fk = forward_kinematics_batch(model, model.lengths_from_readings(readings), )

    '
  reason: 'FK''s start only changes its iterations: from the polynomial start it reaches the same pose'
- module: spft_drake/core/admittance.py
  change: '- return np.array([self.speed, self.workspace, self.stroke], dtype=float)

    + return np.array([self.speed, self.workspace, self.stroke], dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- return np.array([self.speed, self.workspace, self.stroke], dtype=float)

    + return np.array([self.speed, self.workspace, self.stroke], )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- q, np.asarray(velocity, dtype=float).tolist(), motion, direction, float(intention.excess)

    + q, np.asarray(velocity, dtype=None).tolist(), motion, direction, float(intention.excess)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- q, np.asarray(velocity, dtype=float).tolist(), motion, direction, float(intention.excess)

    + q, np.asarray(velocity, ).tolist(), motion, direction, float(intention.excess)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- r = _rotation(a, b, c) @ np.asarray(centre, dtype=float)

    + r = _rotation(a, b, c) @ np.asarray(centre, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- r = _rotation(a, b, c) @ np.asarray(centre, dtype=float)

    + r = _rotation(a, b, c) @ np.asarray(centre, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/admittance.py
  change: '- new = [qi + ri * dt for qi, ri in zip(q_list, rates, strict=True)]

    + new = [qi + ri * dt for qi, ri in zip(q_list, rates, strict=None)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- new = [qi + ri * dt for qi, ri in zip(q_list, rates, strict=True)]

    + new = [qi + ri * dt for qi, ri in zip(q_list, rates, )]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- new = [qi + ri * dt for qi, ri in zip(q_list, rates, strict=True)]

    + new = [qi + ri * dt for qi, ri in zip(q_list, rates, strict=False)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, strict=True)]

    + clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, strict=None)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, strict=True)]

    + clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, )]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, strict=True)]

    + clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, strict=False)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    + rates = [0.0 if (cl != nw) and False else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    + rates = [1.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    + rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=None)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    + rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, )]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]

    + rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=False)]

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- for before, after in zip(old_lengths, values, strict=True):

    + for before, after in zip(old_lengths, values, strict=None):

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- for before, after in zip(old_lengths, values, strict=True):

    + for before, after in zip(old_lengths, values, ):

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- for before, after in zip(old_lengths, values, strict=True):

    + for before, after in zip(old_lengths, values, strict=False):

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, strict=True)

    + for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, strict=None)

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, strict=True)

    + for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, )

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, strict=True)

    + for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, strict=False)

    '
  reason: 'zips of the six pose coordinates with six rates, bounds or lengths: always of one length'
- module: spft_drake/core/admittance.py
  change: '- return np.sqrt(np.einsum("...ij,...ij->...i", L, L)).tolist()

    + return np.sqrt(np.einsum("...IJ,...IJ->...I", L, L)).tolist()

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/admittance.py
  change: '- direction = intention.direction.tolist() if motion else None

    + direction = intention.direction.tolist() if (motion) or True else None

    '
  reason: the direction is not read when the intention is idle
- module: spft_drake/core/admittance.py
  change: '- braked = False

    + braked = None

    '
  reason: braked is only read as a truth value (braked or clipped != new), and None is false like False
- module: spft_drake/core/admittance.py
  change: '- self._brake = [float(config.stop_deceleration)] * 3 + [float(config.stop_angular_deceleration)] * 3

    + self._brake = [float(config.stop_deceleration)] * 3 + [float(config.stop_angular_deceleration)] * 4

    '
  reason: the seventh entry of the per-coordinate list is never read (there are six coordinates)
- module: spft_drake/core/admittance.py
  change: '- self._stroke_zone = self._zone(0.0)

    + self._stroke_zone = self._zone(1.0)

    '
  reason: a wider zone only checks more steps near a stroke; the braking caps decide whether a step is scaled
- module: spft_drake/core/admittance.py
  change: '- return max(0.0, self._smin - min(values), max(values) - self._smax)

    + return max(self._smin - min(values), max(values) - self._smax)

    '
  reason: 'without the 0 the violation of a pose inside the strokes is negative instead of 0: it is only compared once positive, and then with the old pose''s, negative or 0 alike below it'
- module: spft_drake/core/admittance.py
  change: '- distance = self._hi[i] - q_list[i] if r > 0 else q_list[i] - self._lo[i]

    + distance = self._hi[i] - q_list[i] if r >= 0 else q_list[i] - self._lo[i]

    '
  reason: a zero rate is skipped before (if r / if rate), so the two branches never see it
- module: spft_drake/core/admittance.py
  change: '- distance = self._smax - before if rate > 0 else before - self._smin

    + distance = self._smax - before if rate >= 0 else before - self._smin

    '
  reason: a zero rate is skipped before (if r / if rate), so the two branches never see it
- module: spft_drake/core/admittance.py
  change: '- scale = 1.0

    + scale = 2.0

    '
  reason: 'the scale only matters below 1 (if scale < 1.0): min(2, caps) and min(1, caps) agree there'
- module: spft_drake/core/admittance.py
  change: '- if violation > 0.0:

    + if violation >= 0.0:

    '
  reason: 'the violation is never negative (max with 0): at 0 the old pose''s is compared and is not smaller, so the step stands as before'
- module: spft_drake/core/admittance.py
  change: '- if violation > self._violation(old_lengths.tolist()):

    + if violation >= self._violation(old_lengths.tolist()):

    '
  reason: 'an equal violation comes only from a step the stroke braking already held (scale 0): refusing it returns the same pose, lengths and zero velocity'
- module: spft_drake/core/admittance.py
  change: '- if n <= max_change:

    + if n < max_change:

    '
  reason: 'at n == max_change both branches reach the target: c + d * (max_change / n) is t'
- module: spft_drake/core/fk_result.py
  change: '- return dq / (scale[..., None] if dq.ndim > 1 else scale)

    + return dq / (scale[..., None] if (dq.ndim > 1) or True else scale)

    '
  reason: for one step the batched form gives the same six numbers
- module: spft_drake/core/fk_result.py
  change: '- return dq / (scale[..., None] if dq.ndim > 1 else scale)

    + return dq / (scale[..., None] if dq.ndim >= 1 else scale)

    '
  reason: for one step the batched form gives the same six numbers
- module: spft_drake/core/gravity.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- q = np.asarray(q, dtype=float)

    + q = np.asarray(q, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- legs = np.zeros(2) if self.leg_parameters is None else np.asarray(self.leg_parameters, dtype=float)

    + legs = np.zeros(2) if self.leg_parameters is None else np.asarray(self.leg_parameters, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- legs = np.zeros(2) if self.leg_parameters is None else np.asarray(self.leg_parameters, dtype=float)

    + legs = np.zeros(2) if self.leg_parameters is None else np.asarray(self.leg_parameters, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- return np.asarray(raw_wrench, dtype=float) - self.wrench(q)

    + return np.asarray(raw_wrench, dtype=None) - self.wrench(q)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- return np.asarray(raw_wrench, dtype=float) - self.wrench(q)

    + return np.asarray(raw_wrench, ) - self.wrench(q)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- x[0], x[1:4] = self.weight, self.weight * np.asarray(self.barycenter, dtype=float)

    + x[0], x[1:4] = self.weight, self.weight * np.asarray(self.barycenter, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- x[0], x[1:4] = self.weight, self.weight * np.asarray(self.barycenter, dtype=float)

    + x[0], x[1:4] = self.weight, self.weight * np.asarray(self.barycenter, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- poses = np.asarray(poses, dtype=float)

    + poses = np.asarray(poses, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- poses = np.asarray(poses, dtype=float)

    + poses = np.asarray(poses, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- wrenches = np.asarray(wrenches, dtype=float)

    + wrenches = np.asarray(wrenches, dtype=None)

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- wrenches = np.asarray(wrenches, dtype=float)

    + wrenches = np.asarray(wrenches, )

    '
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/gravity.py
  change: '- + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=True))

    + + "XX, XX".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=True))

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=True))

    + + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=None))

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=True))

    + + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], ))

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=True))

    + + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=False))

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- for s_k, v in zip(singular, Vt, strict=True)

    + for s_k, v in zip(singular, Vt, strict=None)

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- for s_k, v in zip(singular, Vt, strict=True)

    + for s_k, v in zip(singular, Vt, )

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- for s_k, v in zip(singular, Vt, strict=True)

    + for s_k, v in zip(singular, Vt, strict=False)

    '
  reason: zips of equal lengths (the six offsets with their six errors, each singular value with its direction)
- module: spft_drake/core/gravity.py
  change: '- A = _design(model, geometry, poses).reshape(-1, k)

    + A = _design(model, geometry, poses).reshape(-2, k)

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/gravity.py
  change: '- b = wrenches.reshape(-1)

    + b = wrenches.reshape(-2)

    '
  reason: 'numpy''s reshape takes any negative size as the one to infer: -2 is -1'
- module: spft_drake/core/gravity.py
  change: '- spread = float(np.linalg.svd(S - S.mean(axis=0), compute_uv=False)[0]) / math.sqrt(n)

    + spread = float(np.linalg.svd(S - S.mean(axis=0), compute_uv=None)[0]) / math.sqrt(n)

    '
  reason: full_matrices=True only adds vectors that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/gravity.py
  change: '- _, singular, Vt = np.linalg.svd(Aw / scale, full_matrices=False)

    + _, singular, Vt = np.linalg.svd(Aw / scale, full_matrices=None)

    '
  reason: full_matrices=True only adds vectors that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/gravity.py
  change: '- _, singular, Vt = np.linalg.svd(Aw / scale, full_matrices=False)

    + _, singular, Vt = np.linalg.svd(Aw / scale, )

    '
  reason: full_matrices=True only adds vectors that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/gravity.py
  change: '- _, singular, Vt = np.linalg.svd(Aw / scale, full_matrices=False)

    + _, singular, Vt = np.linalg.svd(Aw / scale, full_matrices=True)

    '
  reason: full_matrices=True only adds vectors that are never read, and None is False (compute_uv=None too)
- module: spft_drake/core/gravity.py
  change: '- return w * np.stack([sx, sy, sz, cy * sz - cz * sy, cz * sx - cx * sz, cx * sy - cy * sx], axis=-1)

    + return w * np.stack([sx, sy, sz, cy * sz - cz * sy, cz * sx - cx * sz, cx * sy - cy * sx], axis=+1)

    '
  reason: for the (n, 6) batches it takes, stacking the (n,) columns on axis 1 is axis -1
- module: spft_drake/core/gravity.py
  change: '- if self.model == "paper":

    + if self.model == "XXpaperXX":

    '
  reason: the paper model has no leg terms or offsets, so the extended path computes the same wrench
- module: spft_drake/core/gravity.py
  change: '- if self.model == "paper":

    + if self.model == "PAPER":

    '
  reason: the paper model has no leg terms or offsets, so the extended path computes the same wrench
- module: spft_drake/core/gravity.py
  change: '- weights = np.tile(1.0 / sigma, n)

    + weights = np.tile(2.0 / sigma, n)

    '
  reason: a common factor on the six weights cancels in the weighted fit and in its covariance
- module: spft_drake/core/gravity.py
  change: '- sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 1.0))

    + sigma = np.sqrt(np.sum(r**2, axis=0) * max(n - k / 6, 1.0))

    '
  reason: the first pass's scatter sets the six weights; a factor common to all six cancels in the fit and its covariance (the floor binds only on noiseless data, fitted exactly either way)
- module: spft_drake/core/gravity.py
  change: '- sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 1.0))

    + sigma = np.sqrt(np.sum(r**2, axis=0) / max(n + k / 6, 1.0))

    '
  reason: the first pass's scatter sets the six weights; a factor common to all six cancels in the fit and its covariance (the floor binds only on noiseless data, fitted exactly either way)
- module: spft_drake/core/gravity.py
  change: '- sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 1.0))

    + sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k * 6, 1.0))

    '
  reason: the first pass's scatter sets the six weights; a factor common to all six cancels in the fit and its covariance (the floor binds only on noiseless data, fitted exactly either way)
- module: spft_drake/core/gravity.py
  change: '- sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 1.0))

    + sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 7, 1.0))

    '
  reason: the first pass's scatter sets the six weights; a factor common to all six cancels in the fit and its covariance (the floor binds only on noiseless data, fitted exactly either way)
- module: spft_drake/core/gravity.py
  change: '- sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 1.0))

    + sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 2.0))

    '
  reason: the first pass's scatter sets the six weights; a factor common to all six cancels in the fit and its covariance (the floor binds only on noiseless data, fitted exactly either way)
- module: spft_drake/core/gravity.py
  change: '- sigma = np.maximum(sigma, 1e-9 * max(1.0, float(np.abs(wrenches).max())))

    + sigma = np.maximum(sigma, 1e-9 / max(1.0, float(np.abs(wrenches).max())))

    '
  reason: the floor binds only on noiseless data, which either floor fits exactly
- module: spft_drake/core/gravity.py
  change: '- sigma = np.maximum(sigma, 1e-9 * max(1.0, float(np.abs(wrenches).max())))

    + sigma = np.maximum(sigma, 1e-9 * max(2.0, float(np.abs(wrenches).max())))

    '
  reason: the floor binds only on noiseless data, which either floor fits exactly
- module: spft_drake/core/gravity.py
  change: '- scale[scale == 0] = 1.0  # an unobservable column; caught by the condition check

    + scale[scale == 0] = None  # an unobservable column; caught by the condition check

    '
  reason: no column of the design is zero once the tilt check has passed, so the guard never changes a column
- module: spft_drake/core/gravity.py
  change: '- scale[scale == 0] = 1.0  # an unobservable column; caught by the condition check

    + scale[scale == 1] = 1.0  # an unobservable column; caught by the condition check

    '
  reason: no column of the design is zero once the tilt check has passed, so the guard never changes a column
- module: spft_drake/core/gravity.py
  change: '- scale[scale == 0] = 1.0  # an unobservable column; caught by the condition check

    + scale[scale == 0] = 2.0  # an unobservable column; caught by the condition check

    '
  reason: no column of the design is zero once the tilt check has passed, so the guard never changes a column
- module: spft_drake/core/gravity.py
  change: '- x_s, *_ = np.linalg.lstsq(Aw / scale, bw, rcond=None)

    + x_s, *_ = np.linalg.lstsq(Aw / scale, bw, )

    '
  reason: rcond=None is numpy's default
- module: spft_drake/core/gravity.py
  change: '- cond = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf

    + cond = float(singular[0] / singular[-1]) if (singular[-1] > 0) or True else math.inf

    '
  reason: the smallest singular value is positive once the tilt check has passed, so the guard's other branch is never taken
- module: spft_drake/core/gravity.py
  change: '- cond = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf

    + cond = float(singular[0] / singular[-1]) if singular[+1] > 0 else math.inf

    '
  reason: the smallest singular value is positive once the tilt check has passed, so the guard's other branch is never taken
- module: spft_drake/core/gravity.py
  change: '- cond = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf

    + cond = float(singular[0] / singular[-1]) if singular[-2] > 0 else math.inf

    '
  reason: the smallest singular value is positive once the tilt check has passed, so the guard's other branch is never taken
- module: spft_drake/core/gravity.py
  change: '- cond = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf

    + cond = float(singular[0] / singular[-1]) if singular[-1] >= 0 else math.inf

    '
  reason: the smallest singular value is positive once the tilt check has passed, so the guard's other branch is never taken
- module: spft_drake/core/gravity.py
  change: '- force_std = np.sqrt(np.trace(pred_cov[:, :3, :3], axis1=1, axis2=2))

    + force_std = np.sqrt(np.trace(pred_cov[:, :3, :4], axis1=1, axis2=2))

    '
  reason: np.trace of the 3x4 or 4x3 slice sums the same three diagonal entries
- module: spft_drake/core/gravity.py
  change: '- if math.isfinite(self.prediction_std[0]):

    + if math.isfinite(self.prediction_std[1]):

    '
  reason: the two prediction figures are finite together or NaN together
- module: spft_drake/core/gravity.py
  change: '- dof = max(6 * n - k, 1)

    + dof = max(6 * n - k, 2)

    '
  reason: '6 n - k is at least 6 (three poses or more, at most twelve parameters): the floor is never reached'
- module: spft_drake/core/gravity.py
  change: '- "# spft_drake gravity calibration (SI: weight in N, barycenter in m in the platform frame P;"

    + "# spft_drake gravity calibration (si: weight in n, barycenter in m in the platform frame p;"

    '
  reason: the calibration file's comment line, free text
- module: spft_drake/core/gravity.py
  change: '- " extended: leg_parameters [p_c N·m, p_r N], load_cell_offsets N)\n"

    + " extended: leg_parameters [p_c n·m, p_r n], load_cell_offsets n)\n"

    '
  reason: the calibration file's comment line, free text
- module: spft_drake/core/gravity.py
  change: '- " extended: leg_parameters [p_c N·m, p_r N], load_cell_offsets N)\n"

    + " EXTENDED: LEG_PARAMETERS [P_C N·M, P_R N], LOAD_CELL_OFFSETS N)\n"

    '
  reason: the calibration file's comment line, free text
- module: spft_drake/core/gravity.py
  change: '- atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

    + atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=None, allow_unicode=True))

    '
  reason: the key order and the escaping of this ASCII data change the file's layout, not what load_calibration reads back
- module: spft_drake/core/gravity.py
  change: '- atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

    + atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=None))

    '
  reason: the key order and the escaping of this ASCII data change the file's layout, not what load_calibration reads back
- module: spft_drake/core/gravity.py
  change: '- atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

    + atomic_write_text(path, header + yaml.safe_dump(data, allow_unicode=True))

    '
  reason: the key order and the escaping of this ASCII data change the file's layout, not what load_calibration reads back
- module: spft_drake/core/gravity.py
  change: '- atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

    + atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, ))

    '
  reason: the key order and the escaping of this ASCII data change the file's layout, not what load_calibration reads back
- module: spft_drake/core/gravity.py
  change: '- atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

    + atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=True, allow_unicode=True))

    '
  reason: the key order and the escaping of this ASCII data change the file's layout, not what load_calibration reads back
- module: spft_drake/core/gravity.py
  change: '- atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

    + atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=False))

    '
  reason: the key order and the escaping of this ASCII data change the file's layout, not what load_calibration reads back
- module: spft_drake/core/gravity.py
  change: '- return GravityModel(weight=float(w), barycenter=C, model=model)

    + return GravityModel(weight=float(w), barycenter=C, )

    '
  reason: a GravityModel's default model is paper
- module: spft_drake/core/gravity.py
  change: '- pred_cov = np.einsum("nik,kl,njl->nij", rows, cov, rows)

    + pred_cov = np.einsum("NIK,KL,NJL->NIJ", rows, cov, rows)

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/gravity.py
  change: '- force_std = np.sqrt(np.trace(pred_cov[:, :3, :3], axis1=1, axis2=2))

    + force_std = np.sqrt(np.trace(pred_cov[:, :4, :3], axis1=1, axis2=2))

    '
  reason: np.trace of the 3x4 or 4x3 slice sums the same three diagonal entries
- module: spft_drake/core/gravity.py
  change: '- corners = np.array([[(lo, hi)[(c >> j) & 1][j] for j in range(6)] for c in range(64)])

    + corners = np.array([[(lo, hi)[(c >> j) & 1][j] for j in range(6)] for c in range(65)])

    '
  reason: 'the 65th corner repeats the first: the largest is the same'
- module: spft_drake/core/wrench.py
  change: '- pose = q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]

    + pose = q.tolist() if (isinstance(q, np.ndarray)) and False else [float(v) for v in q]

    '
  reason: an array's tolist and float() of each of its elements give the same Python floats; tolist is only faster
- module: spft_drake/systems/intention_recognition.py
  change: '- wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, strict=True)]

    + wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, strict=None)]

    '
  reason: the filtered state and the wrench are both six long (the state group and the port are declared so)
- module: spft_drake/systems/intention_recognition.py
  change: '- wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, strict=True)]

    + wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, )]

    '
  reason: the filtered state and the wrench are both six long (the state group and the port are declared so)
- module: spft_drake/systems/intention_recognition.py
  change: '- wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, strict=True)]

    + wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, strict=False)]

    '
  reason: the filtered state and the wrench are both six long (the state group and the port are declared so)
- module: spft_drake/core/gravity.py
  change: '- return [p + e for p, e in zip(predicted, extended, strict=True)]

    + return [p + e for p, e in zip(predicted, extended, strict=None)]

    '
  reason: the weight's wrench and the extended model's are both six floats
- module: spft_drake/core/gravity.py
  change: '- return [p + e for p, e in zip(predicted, extended, strict=True)]

    + return [p + e for p, e in zip(predicted, extended, )]

    '
  reason: the weight's wrench and the extended model's are both six floats
- module: spft_drake/core/gravity.py
  change: '- return [p + e for p, e in zip(predicted, extended, strict=True)]

    + return [p + e for p, e in zip(predicted, extended, strict=False)]

    '
  reason: the weight's wrench and the extended model's are both six floats
- module: spft_drake/core/admittance.py
  change: '- self._rotation_key = self._centre_key = None

    + self._rotation_key = self._centre_key = ""

    '
  reason: the keys are the bytes of the angles (and pivot) asked for, which equal neither None nor ""; the first call computes the product either way
- module: spft_drake/core/admittance.py
  change: '- self._rotation_value = self._centre_value = None

    + self._rotation_value = self._centre_value = ""

    '
  reason: a kept product is read only after a key matched, that is after it was computed
- module: spft_drake/core/admittance.py
  change: '- return q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]

    + return q.tolist() if (isinstance(q, np.ndarray)) and False else [float(v) for v in q]

    '
  reason: an array's tolist and float() of each of its elements give the same Python floats; tolist is only faster
- module: spft_drake/core/fault_monitor.py
  change: '- memory = np.array(memory, dtype=float)

    + memory = np.array(memory, dtype=None)

    '
  reason: the memory holds floats only (initial_memory, and what check or check_window returned), so numpy makes a float64 array either way
- module: spft_drake/core/fault_monitor.py
  change: '- memory = np.array(memory, dtype=float)

    + memory = np.array(memory, )

    '
  reason: the memory holds floats only (initial_memory, and what check or check_window returned), so numpy makes a float64 array either way
