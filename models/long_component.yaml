# A long rigid component carried by two platforms at once (a fuselage section,
# a rocket stage): spft_drake.multibody.component.ComponentData. SI units.
#
# Frame C: origin at the centre of the component's bottom face, x along it,
# z up when it sits level. The barycentre, the attachment points and the
# reference point are given in C. The component is a solid box for its
# inertia and its picture.
mass: 400.0
size: [3.0, 0.6, 0.4]
barycenter: [0.0, 0.0, 0.2]
# Where each platform holds it (on its bottom face), in the order of the
# scenario's platforms: 2.5 m apart.
attachments:
  - [-1.25, 0.0, 0.0]
  - [1.25, 0.0, 0.0]
# The point whose alignment is judged: the centre of the end that mates.
reference_point: [1.5, 0.0, 0.2]
