"""Build a PyKDL chain from a parsed URDF, as kdl_parser does (Debian has no kdl_parser_py).

Each URDF joint becomes one KDL segment named after its child link: the joint sits at the
joint origin with its axis rotated into the parent frame, f_tip is the joint origin, and the
child's inertia (about its COM, in the link frame) is carried into the segment.
"""
import PyKDL as kdl

from agsim_description.urdf import rpy_to_matrix


def frame(origin):
    """URDF origin -> KDL Frame."""
    R = rpy_to_matrix(origin.rpy)
    rot = kdl.Rotation(*R.flatten().tolist())
    return kdl.Frame(rot, kdl.Vector(*origin.xyz))


def inertia(link):
    """URDF <inertial> -> KDL RigidBodyInertia in the link frame (zero if absent)."""
    if link.inertial is None:
        return kdl.RigidBodyInertia()
    ine = link.inertial
    ixx, ixy, ixz, iyy, iyz, izz = ine.inertia
    f = frame(ine.origin)
    rb = kdl.RigidBodyInertia(ine.mass, kdl.Vector(0, 0, 0),
                              kdl.RotationalInertia(ixx, iyy, izz, ixy, ixz, iyz))
    return f * rb  # rotate to the link frame, then move the COM to the inertial origin


def joint(j):
    """URDF joint -> KDL Joint located at the joint origin."""
    f = frame(j.origin)
    if j.type == "fixed":
        return kdl.Joint(j.name, kdl.Joint.Fixed)
    axis = f.M * kdl.Vector(*j.axis)
    jtype = kdl.Joint.TransAxis if j.type == "prismatic" else kdl.Joint.RotAxis
    return kdl.Joint(j.name, f.p, axis, jtype)


def build_chain(urdf, base, tip):
    """KDL Chain of the joints between two links of a parsed URDF."""
    chain = kdl.Chain()
    for j in urdf.path(base, tip):
        chain.addSegment(kdl.Segment(j.child, joint(j), frame(j.origin), inertia(urdf.links[j.child])))
    return chain
