"""Change 4 of the engine build (app/engine_edits.py): the cloth's implicit solve made cheaper
without changing one bit of what it computes.

Profiled with `perf` in a fold_towel trial on `cloth6` (seed 1, folds=2, no carry-away), the
costliest function of the whole trial was the mass-spring damping term of the solve's matrix
product (18% of all samples): at each of the conjugate-residual solve's up to 300 products it
recomputes every spring's direction (a square root and a division per spring) from positions
that do not change during the solve. The solve also allocates and copies two vectors per
iteration (`multAndAdd` returns a new array; malloc, free and copies ~6% of the samples).

- `MASS_SPRING`: the directions are computed once per solve, where Bullet computes them anyway
  (`addScaledDampingForce`, which `computeResidual` calls before every solve and nothing moves a
  node between the two), and the product reads them; the same operations on the same numbers,
  so the same result. If the cache does not match the springs (never, in 3.2.7), the product
  falls back to Bullet's own loop.
- `CONJUGATE_RESIDUAL`: the two updates `p = beta p + r` and `Ap = beta Ap + Ar` in place, the
  same expression per element.

Checked by trials whose records match the build without this change to every digit
(docs/folding.md, session 35).
"""

MASS_SPRING = "src/BulletSoftBody/btDeformableMassSpringForce.h"
CONJUGATE_RESIDUAL = "src/BulletSoftBody/btConjugateResidual.h"

_DAMPING_FORCE = """	virtual void addScaledDampingForce(btScalar scale, TVStack& force)
	{
"""
_DIFFERENTIAL = "	virtual void addScaledDampingForceDifferential(btScalar scale, const TVStack& dv, TVStack& df)\n"

_CACHED_DIFFERENTIAL = """	// bhg6 (change 4): each spring's direction, computed once per solve (see addScaledDampingForce)
	struct bhg6SpringDir
	{
		btVector3 dir;
		int id1, id2;
		bool along;
	};
	btAlignedObjectArray<bhg6SpringDir> m_bhg6Dirs;
	int bhg6LinkCount() const
	{
		int count = 0;
		for (int i = 0; i < m_softBodies.size(); ++i)
			count += m_softBodies[i]->m_links.size();
		return count;
	}
	// The same test and the same normalisation as Bullet's loops below, on the same positions.
	void bhg6CacheDirections()
	{
		m_bhg6Dirs.resize(bhg6LinkCount());
		int k = 0;
		for (int i = 0; i < m_softBodies.size(); ++i)
		{
			const btSoftBody* psb = m_softBodies[i];
			for (int j = 0; j < psb->m_links.size(); ++j, ++k)
			{
				const btSoftBody::Link& link = psb->m_links[j];
				btSoftBody::Node* node1 = link.m_n[0];
				btSoftBody::Node* node2 = link.m_n[1];
				bhg6SpringDir& d = m_bhg6Dirs[k];
				d.id1 = node1->index;
				d.id2 = node2->index;
				d.along = m_momentum_conserving && (node2->m_x - node1->m_x).norm() > SIMD_EPSILON;
				d.dir = d.along ? (node2->m_x - node1->m_x).normalized() : btVector3(0, 0, 0);
			}
		}
	}

	virtual void addScaledDampingForceDifferential(btScalar scale, const TVStack& dv, TVStack& df)
	{
		if (m_bhg6Dirs.size() != bhg6LinkCount())
		{
			bhg6UncachedDampingForceDifferential(scale, dv, df);
			return;
		}
		int k = 0;
		for (int i = 0; i < m_softBodies.size(); ++i)
		{
			btSoftBody* psb = m_softBodies[i];
			if (!psb->isActive())
			{
				k += psb->m_links.size();
				continue;
			}
			btScalar scaled_k_damp = m_dampingStiffness * scale;
			for (int j = 0; j < psb->m_links.size(); ++j, ++k)
			{
				const bhg6SpringDir& d = m_bhg6Dirs[k];
				btVector3 local_scaled_df = d.along ? scaled_k_damp * (dv[d.id2] - dv[d.id1]).dot(d.dir) * d.dir
													: scaled_k_damp * (dv[d.id2] - dv[d.id1]);
				df[d.id1] += local_scaled_df;
				df[d.id2] -= local_scaled_df;
			}
		}
	}

	// Bullet's own product, kept for a cache that does not match the springs
	void bhg6UncachedDampingForceDifferential(btScalar scale, const TVStack& dv, TVStack& df)
"""

_UPDATES = """			// p = beta*p + r;
			p = this->multAndAdd(beta, p, r);
			// temp_p = beta*temp_p + temp_r;
			temp_p = this->multAndAdd(beta, temp_p, temp_r);
"""
_UPDATES_IN_PLACE = """			// bhg6 (change 4): p = beta*p + r and temp_p = beta*temp_p + temp_r in place (multAndAdd's
			// expression, without a new array per iteration)
			for (int i = 0; i < p.size(); ++i)
				p[i] = beta * p[i] + r[i];
			for (int i = 0; i < temp_p.size(); ++i)
				temp_p[i] = beta * temp_p[i] + temp_r[i];
"""

EDITS = {
    MASS_SPRING: ((_DAMPING_FORCE, _DAMPING_FORCE + "\t\tbhg6CacheDirections();  // bhg6 (change 4)\n"),
                  (_DIFFERENTIAL, _CACHED_DIFFERENTIAL)),
    CONJUGATE_RESIDUAL: ((_UPDATES, _UPDATES_IN_PLACE),),
}
