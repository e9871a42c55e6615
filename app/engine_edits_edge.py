"""Change 3 of the engine build (app/engine_edits.py): edge-against-edge cloth contact, as
(original, replacement) pairs per file, each original found exactly once in Bullet 3.2.7's
source (`EDGE_CONSTRAINTS_SET` is not a pair: it is appended to change 2's own text).

Found with the faces' self-contacts (`FIND`, one contact kept per edge pair by
`KEEP_ONE_PER_PAIR`, cleared each step by `CLEAR`), solved in the contact solve
(`CONSTRAINT`, `EDGE_CONSTRAINTS_SET`, `IN_SOLVE`) and pushed apart after it (`REPULSION`).
"""

# Appended to change 2's face-node block in btDeformableContactProjection::setConstraints.
EDGE_CONSTRAINTS_SET = """		// bhg6: edge against edge, in the solve too (change 3)
		for (int j = 0; j < psb->m_edgeEdgeContacts.size(); ++j)
			m_edgeEdgeConstraints[i].push_back(btDeformableEdgeEdgeContactConstraint(psb->m_edgeEdgeContacts[j]));
"""

_SOLVE_FACE_NODE = """			for (int k = 0; k < m_deformableConstraints[j].size(); ++k)
			{
				btDeformableFaceNodeContactConstraint& constraint = m_deformableConstraints[j][k];
				btScalar localResidualSquare = constraint.solveConstraint(infoGlobal);
				residualSquare = btMax(residualSquare, localResidualSquare);
			}
"""
_FRICTION_FACE_NODE = """		for (int j = 0; j < m_deformableConstraints[i].size(); ++j)
		{
			const btDeformableFaceNodeContactConstraint& constraint = m_deformableConstraints[i][j];"""
IN_SOLVE = ((_SOLVE_FACE_NODE, _SOLVE_FACE_NODE + """			for (int k = 0; k < m_edgeEdgeConstraints[j].size(); ++k)  // bhg6
				residualSquare = btMax(residualSquare, m_edgeEdgeConstraints[j][k].solveConstraint());
"""), (_FRICTION_FACE_NODE, """		// bhg6: the impulses the edge pairs took, kept through the cloth's own solve as the others are
		for (int j = 0; j < m_edgeEdgeConstraints[i].size(); ++j)
		{
			const btDeformableEdgeEdgeContactConstraint& constraint = m_edgeEdgeConstraints[i][j];
			for (int k = 0; k < 4; ++k)
			{
				const btSoftBody::Node* node = constraint.m_contact->m_n[k];
				if (node->m_im != 0)
					f[node->index] += constraint.m_wt[k] * constraint.m_total;
			}
		}
""" + _FRICTION_FACE_NODE), (
    "\t\tm_deformableConstraints.resize(N);\n",
    "\t\tm_deformableConstraints.resize(N);\n\t\tm_edgeEdgeConstraints.resize(N);  // bhg6\n"), (
    "\t\tm_deformableConstraints[i].clear();\n",
    "\t\tm_deformableConstraints[i].clear();\n\t\tm_edgeEdgeConstraints[i].clear();  // bhg6\n"))

CONSTRAINT = ((
    "class btDeformableContactProjection\n",
    """// bhg6: an edge-edge contact in the contact solve (change 3 of app/engine_edits.py): an inelastic
// contact with Coulomb friction on the gap between the closest points (edge a's point minus edge
// b's), by accumulated impulses, as the face-node one (change 2); node k takes wt_k im_k of the
// impulse on the gap, so the gap's velocity changes by the impulse times sum(wt_k^2 im_k).
struct btDeformableEdgeEdgeContactConstraint
{
	const btSoftBody::DeformableEdgeEdgeContact* m_contact;
	btScalar m_wt[4];
	btScalar m_c0;      // the gap's effective mass: 1 / sum(wt_k^2 im_k)
	btVector3 m_total;  // the impulse on the gap so far

	btDeformableEdgeEdgeContactConstraint() {}
	btDeformableEdgeEdgeContactConstraint(const btSoftBody::DeformableEdgeEdgeContact& c)
		: m_contact(&c), m_total(0, 0, 0)
	{
		m_wt[0] = 1 - c.m_s;
		m_wt[1] = c.m_s;
		m_wt[2] = c.m_t - 1;
		m_wt[3] = -c.m_t;
		btScalar w = 0;
		for (int k = 0; k < 4; ++k)
			w += m_wt[k] * m_wt[k] * c.m_n[k]->m_im;
		m_c0 = w > 0 ? 1 / w : 0;
	}
	btScalar solveConstraint()
	{
		if (!(m_c0 > 0))
			return 0;
		const btVector3& n = m_contact->m_normal;
		btVector3 vr(0, 0, 0);
		for (int k = 0; k < 4; ++k)
			vr += m_wt[k] * m_contact->m_n[k]->m_v;
		const btScalar vn = btDot(vr, n);
		const btVector3 vt = vr - vn * n;
		const btScalar pn = btDot(m_total, n);
		const btScalar pnNew = btMax(pn - m_c0 * vn, btScalar(0));
		const btVector3 ptOld = m_total - pn * n;
		btVector3 pt = ptOld - m_c0 * vt;
		const btScalar limit = m_contact->m_friction * pnNew;
		const btScalar ptNorm = pt.safeNorm();
		if (ptNorm > limit)
			pt *= ptNorm > 0 ? limit / ptNorm : 0;
		const btVector3 impulse = (pnNew - pn) * n + (pt - ptOld);
		m_total = pnNew * n + pt;
		for (int k = 0; k < 4; ++k)
			m_contact->m_n[k]->m_v += (m_wt[k] * m_contact->m_n[k]->m_im) * impulse;
		return vn < 0 ? vn * vn : btScalar(0);
	}
};

class btDeformableContactProjection
"""), (
    "\tbtAlignedObjectArray<btAlignedObjectArray<btDeformableFaceNodeContactConstraint> > m_deformableConstraints;\n",
    "\tbtAlignedObjectArray<btAlignedObjectArray<btDeformableFaceNodeContactConstraint> > m_deformableConstraints;\n"
    "\tbtAlignedObjectArray<btAlignedObjectArray<btDeformableEdgeEdgeContactConstraint> > m_edgeEdgeConstraints;  // bhg6\n"))

CONTACT_TYPE = ((
    "\t/* SContact\t\t*/\n\tstruct SContact\n",
    """	// bhg6: two cloth edges nearer than the margin (change 3 of app/engine_edits.py)
	struct DeformableEdgeEdgeContact
	{
		Node* m_n[4];              // edge a: m_n[0], m_n[1]; edge b: m_n[2], m_n[3]
		btScalar m_s, m_t;         // the closest points: a at m_s, b at m_t (0 to 1 along each)
		btVector3 m_normal;        // from b's point towards a's
		btScalar m_margin;
		btScalar m_friction;
		unsigned long long m_key;  // the four node indices: one contact per edge pair
	};
	struct EdgeEdgeKeyLess
	{
		bool operator()(const DeformableEdgeEdgeContact& x, const DeformableEdgeEdgeContact& y) const { return x.m_key < y.m_key; }
	};

	/* SContact\t\t*/
	struct SContact
"""), (
    "\tbtAlignedObjectArray<DeformableFaceNodeContact> m_faceNodeContactsCCD;\n",
    "\tbtAlignedObjectArray<DeformableFaceNodeContact> m_faceNodeContactsCCD;\n"
    "\tbtAlignedObjectArray<DeformableEdgeEdgeContact> m_edgeEdgeContacts;  // bhg6\n"))

REPULSION = ((
    """				if (node_penetration <= 0)
				{
					node->m_v -= I_tilde * node->m_im * vt;
				}
			}
		}
	}
	virtual int calculateSerializeBufferSize() const;
""",
    """				if (node_penetration <= 0)
				{
					node->m_v -= I_tilde * node->m_im * vt;
				}
			}
		}
		applyEdgeEdgeRepulsion(timeStep, applySpringForce);
	}

	// bhg6: an edge pair is found once through every pair of faces holding it: keep one
	void uniqueEdgeEdgeContacts()
	{
		m_edgeEdgeContacts.quickSort(EdgeEdgeKeyLess());
		int kept = 0;
		for (int k = 0; k < m_edgeEdgeContacts.size(); ++k)
			if (kept == 0 || m_edgeEdgeContacts[k].m_key != m_edgeEdgeContacts[kept - 1].m_key)
				m_edgeEdgeContacts[kept++] = m_edgeEdgeContacts[k];
		m_edgeEdgeContacts.resize(kept);
	}

	// bhg6: the edge-edge impulse P n - (friction) on the gap between the closest points
	// (a's minus b's): it stops them approaching, pushes them apart towards the margin as
	// the node-face repulsion above does, and slides them within mu times that impulse.
	// Node k of the pair takes wt_k im_k of it, so the gap's velocity changes by exactly
	// the impulse times w = sum(wt_k^2 im_k).
	void applyEdgeEdgeRepulsion(btScalar timeStep, bool applySpringForce)
	{
		for (int k = 0; k < m_edgeEdgeContacts.size(); ++k)
		{
			const DeformableEdgeEdgeContact& c = m_edgeEdgeContacts[k];
			const btScalar wt[4] = {1 - c.m_s, c.m_s, c.m_t - 1, -c.m_t};
			btVector3 gap(0, 0, 0), vr(0, 0, 0);
			btScalar w = 0;
			for (int i = 0; i < 4; ++i)
			{
				gap += wt[i] * c.m_n[i]->m_x;
				vr += wt[i] * c.m_n[i]->m_v;
				w += wt[i] * wt[i] * c.m_n[i]->m_im;
			}
			if (!(w > 0))
				continue;
			const btVector3& n = c.m_normal;
			const btScalar d = btMax(btScalar(0), c.m_margin - n.dot(gap));
			const btScalar vn = n.dot(vr);
			if (vn > OVERLAP_REDUCTION_FACTOR * d / timeStep)
				continue;
			btScalar dvn = btMax(btScalar(0), -vn);
			if (applySpringForce)
				dvn += btMin(m_repulsionStiffness * timeStep * d * w,
							 btMax(btScalar(0), OVERLAP_REDUCTION_FACTOR * d / timeStep - (vn + dvn)));
			if (!(dvn > 0))
				continue;
			btVector3 impulse = (dvn / w) * n;
			const btVector3 vt = vr - vn * n;
			const btScalar vtNorm = vt.safeNorm();
			if (vtNorm > SIMD_EPSILON)
				impulse -= vt * (btMin(vtNorm, c.m_friction * dvn) / (vtNorm * w));
			for (int i = 0; i < 4; ++i)
				c.m_n[i]->m_v += (wt[i] * c.m_n[i]->m_im) * impulse;
		}
	}
	virtual int calculateSerializeBufferSize() const;
"""),)

_SELF_CONTACT = """	struct CollideFF_DD : btDbvt::ICollide
	{
		void Process(const btDbvntNode* lface1,
					 const btDbvntNode* lface2)
		{
			btSoftBody::Face* f1 = (btSoftBody::Face*)lface1->data;
			btSoftBody::Face* f2 = (btSoftBody::Face*)lface2->data;
			if (f1 != f2)
			{
				Repel(f1, f2);
				Repel(f2, f1);
			}
		}
"""
_REPEL_BOTH = "\t\t\t\tRepel(f2, f1);\n"
FIND = ((_SELF_CONTACT, _SELF_CONTACT.replace(_REPEL_BOTH, _REPEL_BOTH + "\t\t\t\tEdgeEdge(f1, f2);  // bhg6\n") + """		// bhg6: each edge of f1 against each edge of f2 (faces sharing a node are skipped, as
		// in Repel). Each pair is written with the edge of the lower first node as a, so that
		// the copies found through other faces are equal and one is kept.
		void EdgeEdge(btSoftBody::Face* f1, btSoftBody::Face* f2)
		{
			for (int i = 0; i < 3; ++i)
				for (int j = 0; j < 3; ++j)
					if (f1->m_n[i] == f2->m_n[j])
						return;
			for (int i = 0; i < 3; ++i)
			{
				btSoftBody::Node* a[2] = {f1->m_n[i], f1->m_n[(i + 1) % 3]};
				if (a[1] < a[0])
					btSwap(a[0], a[1]);
				for (int j = 0; j < 3; ++j)
				{
					btSoftBody::Node* b[2] = {f2->m_n[j], f2->m_n[(j + 1) % 3]};
					if (b[1] < b[0])
						btSwap(b[0], b[1]);
					if (b[0] < a[0])
						EdgePair(b, a);
					else
						EdgePair(a, b);
				}
			}
		}
		// The closest points of a0 + s (a1 - a0) and b0 + t (b1 - b0), s and t in [0, 1]
		// (Ericson, Real-Time Collision Detection, 5.1.9); nearer than mrg is a contact.
		void EdgePair(btSoftBody::Node* const* a, btSoftBody::Node* const* b)
		{
			const btVector3 d1 = a[1]->m_x - a[0]->m_x, d2 = b[1]->m_x - b[0]->m_x, r = a[0]->m_x - b[0]->m_x;
			const btScalar A = d1.dot(d1), E = d2.dot(d2), F = d2.dot(r), C = d1.dot(r), B = d1.dot(d2);
			if (A < SIMD_EPSILON || E < SIMD_EPSILON)
				return;
			const btScalar denom = A * E - B * B;
			btScalar s = denom > SIMD_EPSILON * A * E ? btClamped((B * F - C * E) / denom, btScalar(0), btScalar(1)) : btScalar(0);
			btScalar t = (B * s + F) / E;
			if (t < 0)
			{
				t = 0;
				s = btClamped(-C / A, btScalar(0), btScalar(1));
			}
			else if (t > 1)
			{
				t = 1;
				s = btClamped((B - C) / A, btScalar(0), btScalar(1));
			}
			const btVector3 gap = (a[0]->m_x + s * d1) - (b[0]->m_x + t * d2);
			const btScalar dist = gap.norm();
			if (dist >= mrg)
				return;
			btVector3 n = dist > SIMD_EPSILON ? gap / dist : d1.cross(d2);
			if (!(n.norm() > SIMD_EPSILON))
				return;
			n.normalize();
			btSoftBody::DeformableEdgeEdgeContact c;
			const btSoftBody::Node* base = &psb[0]->m_nodes[0];
			const unsigned long long count = psb[0]->m_nodes.size();
			c.m_key = 0;
			for (int k = 0; k < 2; ++k)
			{
				c.m_n[k] = a[k];
				c.m_n[2 + k] = b[k];
			}
			for (int k = 0; k < 4; ++k)
				c.m_key = c.m_key * count + (unsigned long long)(c.m_n[k] - base);
			c.m_s = s;
			c.m_t = t;
			c.m_normal = n;
			c.m_margin = mrg;
			c.m_friction = psb[0]->m_cfg.kDF * psb[1]->m_cfg.kDF;
			psb[0]->m_edgeEdgeContacts.push_back(c);
		}
"""),)

KEEP_ONE_PER_PAIR = ((
    "\t\t\t\t\t\tcalculateNormalCone(this->m_fdbvnt);\n\t\t\t\t\t\tthis->m_fdbvt.selfCollideT(m_fdbvnt, docollide);\n",
    "\t\t\t\t\t\tcalculateNormalCone(this->m_fdbvnt);\n\t\t\t\t\t\tthis->m_fdbvt.selfCollideT(m_fdbvnt, docollide);\n"
    "\t\t\t\t\t\tuniqueEdgeEdgeContacts();  // bhg6\n"),)

CLEAR = ((
    "\t\t\tpsb->m_faceNodeContactsCCD.resize(0);\n",
    "\t\t\tpsb->m_faceNodeContactsCCD.resize(0);\n\t\t\tpsb->m_edgeEdgeContacts.resize(0);  // bhg6\n"),)
