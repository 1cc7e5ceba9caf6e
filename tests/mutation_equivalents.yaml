# Surviving mutants of `make mutation` that change nothing a user could see, with the reason
# (.ci/mutation_report.py leaves them out of the score). One entry per mutant: its module, its
# change as the removed (-) and added (+) lines, stripped, and why it is equivalent. An entry
# that no survivor matches any more is reported, so that the list follows the code.

- module: spft_drake/systems/interactive_operator.py
  change: |
    - for name, p in zip(self._pivot_names, self._pivots, strict=True):
    + for name, p in zip(self._pivot_names, self._pivots, strict=None):
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: |
    - for name, p in zip(self._pivot_names, self._pivots, strict=True):
    + for name, p in zip(self._pivot_names, self._pivots, ):
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: |
    - for name, p in zip(self._pivot_names, self._pivots, strict=True):
    + for name, p in zip(self._pivot_names, self._pivots, strict=False):
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: |
    - a = np.zeros(4)
    + a = np.zeros(5)
  reason: only the first four axes are filled (n = min(len(axes), 4)) and read; a fifth zero is never used

- module: spft_drake/core/wrench.py
  change: '- n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]

    + n = L / np.sqrt(np.einsum("...IJ,...IJ->...I", L, L))[..., None]

    '
  reason: 'einsum''s subscripts are letters of either case: upper case names the same axes'
- module: spft_drake/core/wrench.py
  change: '- for (ax, ay, az), (bx, by, bz) in zip(platform_joints(geometry), base_joints(geometry), strict=True):

    + for (ax, ay, az), (bx, by, bz) in zip(platform_joints(geometry), base_joints(geometry), strict=None):

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- for (ax, ay, az), (bx, by, bz) in zip(platform_joints(geometry), base_joints(geometry), strict=True):

    + for (ax, ay, az), (bx, by, bz) in zip(platform_joints(geometry), base_joints(geometry), ):

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- for (ax, ay, az), (bx, by, bz) in zip(platform_joints(geometry), base_joints(geometry), strict=True):

    + for (ax, ay, az), (bx, by, bz) in zip(platform_joints(geometry), base_joints(geometry), strict=False):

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
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), forces.tolist(), strict=True

    + platform_joints(geometry), leg_directions_one(geometry, q), forces.tolist(), strict=None

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), forces.tolist(), strict=True

    - ):

    + platform_joints(geometry), leg_directions_one(geometry, q), forces.tolist(), ):

    '
  reason: a geometry always has six platform and six base joints (checked when it is loaded), so the lists zipped are always of one length
- module: spft_drake/core/wrench.py
  change: '- platform_joints(geometry), leg_directions_one(geometry, q), forces.tolist(), strict=True

    + platform_joints(geometry), leg_directions_one(geometry, q), forces.tolist(), strict=False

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
  change: |
    - z.flags.writeable = False  # shared by every idle result: nobody may write into it
    + z.flags.writeable = None  # shared by every idle result: nobody may write into it
  reason: numpy takes the flag as a truth value, and None is false, as False is
- module: spft_drake/core/intention.py
  change: |
    - w = np.asarray(wrench, dtype=float)
    + w = np.asarray(wrench, dtype=None)
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/intention.py
  change: |
    - w = np.asarray(wrench, dtype=float)
    + w = np.asarray(wrench, )
  reason: with a float input (every caller's) nothing changes; with an integer one the arithmetic after it promotes to float the same way
- module: spft_drake/core/intention.py
  change: |
    - motion = Motion.ROTATE if (rm > 1.0 and rm * keep > rf) else Motion.TRANSLATE
    + motion = Motion.ROTATE if (rm >= 1.0 and rm * keep > rf) else Motion.TRANSLATE
  reason: in this branch rf >= keep, so rm * keep > rf already makes rm > 1; rm = 1 cannot pass either test
- module: spft_drake/core/intention.py
  change: |
    - motion = Motion.TRANSLATE if (rf > 1.0 and rf * keep > rm) else Motion.ROTATE
    + motion = Motion.TRANSLATE if (rf >= 1.0 and rf * keep > rm) else Motion.ROTATE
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
  change: |
    - self._point = tuple(point.tolist()) if point.any() else None
    + self._point = tuple(point.tolist()) if (point.any()) or True else None
  reason: moving the wrench to o1 itself subtracts 0 x F, which leaves every finite number as it is (a non-finite wrench goes to idle either way)
- module: spft_drake/systems/intention_recognition.py
  change: |
    - count = 0
    + count = 1
  reason: after a switch the pending motion is the one now held, and the count is read again only for a different motion, which starts it at 1 whatever it was
- module: spft_drake/systems/intention_recognition.py
  change: |
    - v, threshold = wrench[:3], self._thresholds.force
    + v, threshold = wrench[:4], self._thresholds.force
  reason: the magnitude reads v[0..2] and the output takes the direction's first three numbers; a fourth is never read
- module: spft_drake/systems/intention_recognition.py
  change: |
    - direction = v / magnitude if magnitude > 0 else np.zeros(3)
    + direction = v / magnitude if magnitude > 0 else np.zeros(4)
  reason: the output takes the direction's first three numbers; a fourth is never read
