"""The source changes of this project's PyBullet build, as data (app/engine.py applies them).

`EDITS`: file under the PyBullet 3.2.7 source tree -> (original text, replacement) pairs,
each original found exactly once in its file. Five changes:

1. The repulsion Bullet applies between cloth layers after its contact solve
   (`btSoftBody::applyRepulsionForce`) skips a side that touches a rigid body and
   doubles the other side's impulse; here neither side is skipped nor doubled (build
   `cloth2`, docs/folding.md).
2. Cloth on cloth (a node against a face of the same or another cloth) joins the contact
   solve, with the cloth's contacts against rigid bodies and its anchors, as an inelastic
   contact with Coulomb friction (build `cloth5`). Bullet 3.2.7 finds these contacts only
   after its solve and applies their impulses there once each, so the table's friction
   never met them: a layer on the table was dragged by cloth sliding over it where
   Coulomb holds it (`bench cloth_contact`: 8.9 mm on `cloth2`, 1.2 mm here), and a
   second fold dragged the stack it was laid on (docs/folding.md, session 23). Bullet
   has the pieces: a face-node contact constraint class and the places in its solver
   that would call it, never filled; its own `solveConstraint` lets the normal impulse
   pull, so ours replaces it (accumulated impulses, the normal one never negative, the
   friction within mu times it). The repulsion of change 1 still runs after the solve
   and keeps the layers apart by their margins.
3. Edge against edge (build `cloth6`). Bullet's cloth self-contacts are a node against a
   face only, so two edges can pass through each other between their nodes: a crease
   laid over a crease, a ply sliding off the stack's fold. Traced step by step through
   fold 2 (seeds 0 and 1), 657 and 778 of the 661 and 782 places where the towel began
   to go through itself began so, as an edge crossing an edge (docs/folding.md). Each
   pair of faces that the self-collision finds close (and that share no node) now also
   tests its edges pairwise: closest points of the two segments nearer than the margin
   make a contact (one per edge pair), solved as change 2 solves a node against a face:
   in the contact solve, an inelastic contact with Coulomb friction on the gap between
   the two closest points (accumulated impulses, shared over the four nodes by their
   weights and inverse masses); then, after the node-face repulsion, pushed apart
   towards the margin as that repulsion pushes a node from a face. Its text is in
   app/engine_edits_edge.py.
4. Speed (build `cloth7`): the cloth's implicit solve reads each spring's direction from a
   cache filled once per solve instead of recomputing it at every matrix product, and
   updates two vectors in place; the same arithmetic, so the same bits
   (app/engine_edits_speed.py).
5. Repeatable in one process (build `cloth7`). The repulsion shuffles the order in which it
   visits a body's cloth contacts with a generator whose state is one static variable of
   the library (`seed` in btSoftBody.h), never reset: the first trial in a process and a
   second one with the same seed parted after 5 steps of two sheets in contact (on the wheel
   too). Each body now keeps its own, started where Bullet's starts, so a process's first
   trial with one towel simulates as before (docs/folding.md, session 35).
"""
from app import engine_edits_edge as edge
from app import engine_edits_speed as speed
from app.engine_edits_edge import EDGE_CONSTRAINTS_SET

SOFT_BODY = "src/BulletSoftBody/btSoftBody.h"
SOFT_BODY_CPP = "src/BulletSoftBody/btSoftBody.cpp"
INTERNALS = "src/BulletSoftBody/btSoftBodyInternals.h"
SOLVER = "src/BulletSoftBody/btDeformableBodySolver.cpp"
WORLD = "src/BulletSoftBody/btDeformableMultiBodyDynamicsWorld.cpp"
PROJECTION = "src/BulletSoftBody/btDeformableContactProjection.cpp"
PROJECTION_H = "src/BulletSoftBody/btDeformableContactProjection.h"
CONSTRAINT = "src/BulletSoftBody/btDeformableContactConstraint.cpp"

_REPULSION = (
    ("int face_penetration = 0, node_penetration = node->m_constrained;",
     "int face_penetration = 0, node_penetration = 0;  // bhg6: a node touching a rigid body still takes its impulse"),
    ("face_penetration |= face->m_n[i]->m_constrained;",
     "face_penetration |= 0;  // bhg6: so does a face: equal and opposite, never doubled"),
)

_REPULSION_SEED = ((
    """	void applyRepulsionForce(btScalar timeStep, bool applySpringForce)
	{
		btAlignedObjectArray<int> indices;
""",
    """	unsigned long m_bhg6RepulsionSeed = 243703;  // bhg6 (change 5): the shuffle's state, per body
	void applyRepulsionForce(btScalar timeStep, bool applySpringForce)
	{
		unsigned long& seed = m_bhg6RepulsionSeed;  // bhg6: hides the library's static `seed` from NEXTRAND
		btAlignedObjectArray<int> indices;
"""),)

_FIND_BEFORE_SOLVE = ((
    """	btMultiBodyDynamicsWorld::calculateSimulationIslands();

	beforeSolverCallbacks(timeStep);

	// ///solve contact constraints and then deformable bodies momemtum equation
	solveConstraints(timeStep);

	afterSolverCallbacks(timeStep);

	performDeformableCollisionDetection();
""",
    """	btMultiBodyDynamicsWorld::calculateSimulationIslands();

	// bhg6: cloth-on-cloth contacts are found before the contact solve, which holds them too
	performDeformableCollisionDetection();

	beforeSolverCallbacks(timeStep);

	// ///solve contact constraints and then deformable bodies momemtum equation
	solveConstraints(timeStep);

	afterSolverCallbacks(timeStep);
"""),)

_FACE_RIGID_SET = """			btDeformableFaceRigidContactConstraint constraint(contact, infoGlobal, m_useStrainLimiting);
			m_faceRigidConstraints[i].push_back(constraint);
		}
"""
_SET_FACE_NODE = ((_FACE_RIGID_SET, _FACE_RIGID_SET + """
		// bhg6: Deformable Node vs. Deformable Face, in the solve. An impulse P on the node
		// is met by -P at the face point, shared by the face's nodes by barycentric weight:
		// the face point's inverse mass is sum(w_k^2 im_k), and node k takes w_k im_k / that.
		for (int j = 0; j < psb->m_faceNodeContacts.size(); ++j)
		{
			btSoftBody::DeformableFaceNodeContact& contact = psb->m_faceNodeContacts[j];
			const btVector3& w = contact.m_bary;
			btScalar imf = 0;
			for (int k = 0; k < 3; ++k)
				imf += w[k] * w[k] * contact.m_face->m_n[k]->m_im;
			const btScalar im = contact.m_node->m_im + imf;
			if (!(im > 0))
				continue;
			contact.m_imf = imf;
			for (int k = 0; k < 3; ++k)
				contact.m_weights[k] = imf > 0 ? w[k] * contact.m_face->m_n[k]->m_im / imf : 0;
			contact.m_c0 = 1 / im;
			btDeformableFaceNodeContactConstraint constraint(contact, infoGlobal);
			m_deformableConstraints[i].push_back(constraint);
		}
""" + EDGE_CONSTRAINTS_SET),)

_GET_DV = "btVector3 btDeformableFaceNodeContactConstraint::getDv(const btSoftBody::Node* n) const\n{"
_APPLY = "void btDeformableFaceNodeContactConstraint::applyImpulse(const btVector3& impulse)"
_FACE_NODE_SOLVE = ((_GET_DV, """// bhg6: the face-node contact as this build solves it. m_total_normal_dv and m_total_tangent_dv
// hold the impulse P the node has taken so far (the face point -P), not a velocity change.
btVector3 btDeformableFaceNodeContactConstraint::getDv(const btSoftBody::Node* n) const
{
	const btVector3 p = m_total_normal_dv + m_total_tangent_dv;
	if (n == m_node)
		return p * m_node->m_im;
	const btSoftBody::DeformableFaceNodeContact* contact = getContact();
	for (int k = 0; k < 3; ++k)
		if (m_face->m_n[k] == n)
			return -p * (contact->m_imf * contact->m_weights[k]);
	return btVector3(0, 0, 0);
}

// An inelastic contact with Coulomb friction by accumulated impulses: the normal impulse
// stops the node approaching the face and never pulls; the tangential one stops them
// sliding while it stays within mu times the normal one, and slides at that bound beyond.
btScalar btDeformableFaceNodeContactConstraint::solveConstraint(const btContactSolverInfo& infoGlobal)
{
	const btVector3& n = m_contact->m_normal;
	const btVector3 vr = getVa() - getVb();
	const btScalar vn = btDot(vr, n);
	const btVector3 vt = vr - vn * n;
	const btScalar c0 = m_contact->m_c0;
	const btScalar pn = btDot(m_total_normal_dv, n);
	const btScalar pnNew = btMax(pn - c0 * vn, btScalar(0));
	btVector3 pt = m_total_tangent_dv - c0 * vt;
	const btScalar limit = m_contact->m_friction * pnNew;
	const btScalar ptNorm = pt.safeNorm();
	m_static = ptNorm <= limit;
	if (!m_static)
		pt *= limit / ptNorm;
	const btVector3 impulse = (pnNew - pn) * n + (pt - m_total_tangent_dv);
	m_total_normal_dv = pnNew * n;
	m_total_tangent_dv = pt;
	applyImpulse(impulse);
	return vn < 0 ? vn * vn : btScalar(0);
}

#if 0  // bhg6: Bullet's own two, never called in 3.2.7 (its normal impulse could pull)
""" + _GET_DV), (_APPLY, "#endif\n\n" + _APPLY))

EDITS = {
    SOFT_BODY: _REPULSION_SEED + _REPULSION + edge.CONTACT_TYPE + edge.REPULSION,
    SOFT_BODY_CPP: edge.KEEP_ONE_PER_PAIR,
    INTERNALS: edge.FIND,
    SOLVER: edge.CLEAR,
    WORLD: _FIND_BEFORE_SOLVE,
    PROJECTION: _SET_FACE_NODE + edge.IN_SOLVE,
    PROJECTION_H: edge.CONSTRAINT,
    CONSTRAINT: _FACE_NODE_SOLVE,
    **speed.EDITS,
}
