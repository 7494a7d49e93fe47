"""docs/model.md §10, test 7: the trilinear deposit, interpolation and back-coupling are adjoint and exact.

Claims (tolerance 1e-12 each): weights sum to 1 for every particle, near walls too; a linear field
is interpolated exactly where all 8 nodes are fluid; sum_n phi_n = sum_p V_p; and the momentum
given to the fluid balances the particles' exactly, sum_n (1 - phi_n) F_n = -sum_p F_h,p.
"""

import numpy as np
import pytest

from solver import coupling, forces


def staircase_pipe_mask(n=28, nz=16, radius=13.1):
    # The paper's staircase section (docs/model.md §7.1), built here so the test does not depend on
    # the fluid module: axis on a node corner, fluid where r < D/2.
    i = np.arange(n) - (n - 1) / 2
    r2 = i[:, None] ** 2 + i[None, :] ** 2
    solid2d = r2 >= radius ** 2
    return np.repeat(solid2d[:, :, None], nz, axis=2)


def random_particles_in_cylinder(rng, count, axis=13.5, wall_radius=13.11, r_p=0.258, nz=16):
    radius = (wall_radius - r_p) * np.sqrt(rng.random(count))
    angle = 2 * np.pi * rng.random(count)
    z = rng.uniform(1.5 + r_p, nz - 1.5 - r_p, count)
    return np.column_stack([axis + radius * np.cos(angle), axis + radius * np.sin(angle), z])


@pytest.fixture
def pipe_case():
    rng = np.random.default_rng(7)
    solid = staircase_pipe_mask()
    position = random_particles_in_cylinder(rng, 3000)
    work = coupling.CouplingWorkspace(solid, len(position))
    work.update_weights(position)
    volume = np.full(len(position), 4 / 3 * np.pi * 0.258 ** 3)
    return rng, solid, position, work, volume


def test_weights_sum_to_one_including_wall_particles(pipe_case):
    _, solid, position, work, _ = pipe_case
    assert solid.sum() // solid.shape[2] == 784 - 540
    np.testing.assert_allclose(work.weights.sum(axis=1), 1.0, atol=1e-12)
    # some particles straddle the staircase, so the renormalisation is exercised
    touches_wall = (work.weights == 0).any(axis=1)
    assert touches_wall.sum() > 50


def test_deposited_volume_equals_particle_volume(pipe_case):
    _, solid, _, work, volume = pipe_case
    work.deposit(volume)
    assert abs(work.phi.sum() - volume.sum()) < 1e-12 * volume.sum()
    assert np.all(work.phi[solid] == 0.0)


def test_linear_field_is_interpolated_exactly_in_the_interior():
    rng = np.random.default_rng(3)
    shape = (10, 11, 12)
    solid = np.zeros(shape, dtype=bool)
    position = rng.uniform(0.0, 1.0, (500, 3)) * (np.array(shape) - 1)
    work = coupling.CouplingWorkspace(solid, len(position))
    work.update_weights(position)
    x, y, z = np.meshgrid(*[np.arange(s, dtype=float) for s in shape], indexing="ij")
    scalar = 0.3 + 0.7 * x - 1.1 * y + 0.25 * z
    out = np.empty(len(position))
    coupling.interpolate_scalar(scalar, work.nodes, work.weights, out)
    expected = 0.3 + 0.7 * position[:, 0] - 1.1 * position[:, 1] + 0.25 * position[:, 2]
    np.testing.assert_allclose(out, expected, atol=1e-12)
    vector = np.stack([scalar, 2 * scalar, -x])
    out3 = np.empty((len(position), 3))
    coupling.interpolate_vector(vector, work.nodes, work.weights, out3)
    np.testing.assert_allclose(out3, np.column_stack([expected, 2 * expected, -position[:, 0]]),
                               atol=1e-12)


def reaction_force_reference(work, fluid_on_particle):
    """F_n = -sum_p W_np F_h,p / (1 - phi_n) (§3.1, §3.4), written with NumPy."""
    g = np.zeros((3, work.phi.size))
    for d in range(3):
        np.add.at(g[d], work.nodes.ravel(), -(work.weights * fluid_on_particle[:, d:d + 1]).ravel())
    fluid_fraction = 1.0 - np.minimum(work.phi, forces.SOLIDS_FRACTION_CLIP)
    return g.reshape((3,) + work.phi.shape) / fluid_fraction


def reaction_force(work, fluid_on_particle, share=0.0):
    """The step's path: spread G, smooth with ``share``, divide by (1 - phi)."""
    momentum = np.zeros((3,) + work.phi.shape)
    coupling.spread_reaction_momentum(work.nodes, work.weights, fluid_on_particle, momentum)
    force = np.full_like(momentum, np.nan)  # every node is written, solid ones with 0
    coupling.momentum_to_force(momentum, work.phi, work.solid, work.periodic, share, force)
    return force


def test_back_coupling_conserves_momentum(pipe_case):
    rng, _, _, work, volume = pipe_case
    # a dense cluster so that some nodes exceed the clipping threshold as well
    work.deposit(volume * 40)
    assert work.phi.max() > forces.SOLIDS_FRACTION_CLIP
    fluid_on_particle = rng.normal(size=(len(volume), 3))
    force = reaction_force(work, fluid_on_particle)
    np.testing.assert_allclose(force, reaction_force_reference(work, fluid_on_particle), rtol=0,
                               atol=1e-14 * np.abs(force).max())
    fluid_fraction = 1.0 - np.minimum(work.phi, forces.SOLIDS_FRACTION_CLIP)
    fluid_momentum = (fluid_fraction[None] * force).reshape(3, -1).sum(axis=1)
    np.testing.assert_allclose(fluid_momentum, -fluid_on_particle.sum(axis=0), atol=1e-12 * len(volume))


def test_periodic_axis_wraps_the_deposit():
    solid = np.zeros((4, 4, 6), dtype=bool)
    position = np.array([[1.5, 1.5, 5.75]])
    work = coupling.CouplingWorkspace(solid, 1, periodic=(False, False, True))
    work.update_weights(position)
    work.deposit(np.array([1.0]))
    # 25 % of the volume wraps round to layer 0
    assert work.phi[:, :, 0].sum() == pytest.approx(0.75)
    assert work.phi[:, :, 5].sum() == pytest.approx(0.25)


def test_self_volume_share_is_between_an_eighth_and_all():
    # §3.2: an isolated particle sees V_p sum W^2, between V_p/8 (centred in a cell) and V_p (on a node)
    solid = np.zeros((4, 4, 4), dtype=bool)
    position = np.array([[1.5, 1.5, 1.5], [1.0, 1.0, 1.0], [1.2, 1.7, 1.4]])
    work = coupling.CouplingWorkspace(solid, 3)
    work.update_weights(position)
    share = np.empty(3)
    coupling.self_volume_fraction(work.weights, np.ones(3), share)
    np.testing.assert_allclose(share[:2], [1 / 8, 1.0], atol=1e-14)
    # off-centre: prod_d (s_d^2 + (1 - s_d)^2) at s = (0.2, 0.7, 0.4) = 0.68 * 0.58 * 0.52
    assert share[2] == pytest.approx(0.68 * 0.58 * 0.52, rel=1e-12)


def test_material_acceleration_of_a_steady_linear_shear_is_zero_and_curl_is_exact():
    shape = (6, 6, 6)
    solid = np.zeros(shape, dtype=bool)
    x, y, z = np.meshgrid(*[np.arange(s, dtype=float) for s in shape], indexing="ij")
    u = np.stack([0.01 * y, np.zeros(shape), np.zeros(shape)])
    phi = 0.01 * z
    acc = np.empty_like(u)
    record = np.empty((u[0].size, coupling.NODE_FIELDS))
    coupling.vorticity_and_material_acceleration(u, u.copy(), phi, solid, np.zeros(3, bool), acc,
                                                 record)
    vort = record[:, coupling.NODE_VORTICITY:coupling.NODE_VORTICITY + 3].T.reshape(u.shape)
    np.testing.assert_allclose(vort[2], -0.01, atol=1e-15)
    np.testing.assert_allclose(vort[:2], 0.0, atol=1e-15)
    # u . grad u = u_y du/dy = 0 for simple shear
    np.testing.assert_allclose(acc, 0.0, atol=1e-15)
    # and a uniform acceleration shows up as du/dt
    acc2 = np.empty_like(u)
    coupling.vorticity_and_material_acceleration(u + 1e-4, u, phi, solid, np.zeros(3, bool), acc2,
                                                 record)
    np.testing.assert_allclose(acc2[1:], 1e-4, atol=1e-15)
    # the record a bead gathers: mean velocity, curl, Du/Dt and phi of each node, row-major
    expected = np.concatenate([(u + 0.5e-4), vort, acc2, phi[None]]).reshape(10, -1).T
    np.testing.assert_allclose(record, expected, rtol=0, atol=1e-17)


def test_filtered_material_acceleration_is_an_exponential_average():
    shape = (5, 5, 5)
    solid = np.zeros(shape, dtype=bool)
    solid[0] = True
    u_old = np.zeros((3,) + shape)
    u = np.full((3,) + shape, 2e-4)
    u[:, solid] = 0.0
    acc = np.zeros((3,) + shape)
    acc[:, ~solid] = 1e-4
    record = np.empty((solid.size, coupling.NODE_FIELDS))
    coupling.vorticity_and_material_acceleration(u, u_old, np.zeros(shape), solid,
                                                 np.zeros(3, bool), acc, record, 0.25)
    # interior nodes: Du/Dt = 2e-4 (uniform u, no gradient); a <- a + 0.25 (2e-4 - a)
    interior = (slice(None), slice(2, 4), slice(1, 4), slice(1, 4))
    np.testing.assert_allclose(acc[interior], 1.25e-4, rtol=1e-14)
    rows = record.reshape(shape + (coupling.NODE_FIELDS,))
    np.testing.assert_allclose(rows[2:4, 1:4, 1:4, coupling.NODE_MATERIAL_ACCELERATION:
                                    coupling.NODE_MATERIAL_ACCELERATION + 3], 1.25e-4, rtol=1e-14)
    # solid nodes: everything zero
    assert not np.any(acc[:, solid]) and not np.any(rows[0])


def test_a_particle_with_only_solid_neighbours_goes_to_its_nearest_fluid_node():
    # the particles' cylinder and the fluid's staircase differ (docs/model.md §7.1): a bead can
    # overlap the wall into a notch where all 8 surrounding nodes are solid
    solid = np.ones((6, 6, 6), dtype=bool)
    solid[1, 1, 2] = False
    solid[4, 4, 4] = False
    position = np.array([[2.3, 2.4, 2.5]])
    work = coupling.CouplingWorkspace(solid, 1)
    work.update_weights(position)
    assert work.weights.sum() == pytest.approx(1.0, abs=1e-14)
    work.deposit(np.array([0.07]))
    assert work.phi[1, 1, 2] == pytest.approx(0.07, abs=1e-15)
    field = np.zeros((6, 6, 6))
    field[1, 1, 2] = 3.0
    out = np.empty(1)
    coupling.interpolate_scalar(field, work.nodes, work.weights, out)
    assert out[0] == 3.0
    # and with no fluid node in reach the workspace refuses
    with pytest.raises(RuntimeError, match="left the fluid domain"):
        work.update_weights(np.array([[0.2, 4.5, 0.3]]))


def test_smoothing_the_exchange_keeps_the_momentum_balance_exact(pipe_case):
    rng, _, _, work, volume = pipe_case
    work.deposit(volume * 30)
    fluid_on_particle = rng.normal(size=(len(volume), 3))
    peak = np.abs(reaction_force(work, fluid_on_particle)).max()
    force = reaction_force(work, fluid_on_particle, share=0.1)
    fluid_fraction = 1.0 - np.minimum(work.phi, forces.SOLIDS_FRACTION_CLIP)
    fluid_momentum = (fluid_fraction[None] * force).reshape(3, -1).sum(axis=1)
    np.testing.assert_allclose(fluid_momentum, -fluid_on_particle.sum(axis=0),
                               atol=1e-12 * len(volume))
    assert np.all(force[:, work.solid] == 0.0)
    assert np.abs(force).max() < peak       # it does smooth


@pytest.mark.parametrize("exclude_self", [False, True])
def test_fused_interpolation_equals_the_field_by_field_gathers(pipe_case, exclude_self):
    rng, solid, _, work, volume = pipe_case
    work.deposit(volume)
    shape = solid.shape
    u, u_old, vort, acc = (rng.normal(size=(3,) + shape) for _ in range(4))
    n = len(volume)
    outs = [np.empty((n, 3)) for _ in range(3)] + [np.empty(n), np.empty(n), np.empty(n)]
    # the per-node record (coupling.NODE_FIELDS columns) written with NumPy
    record = np.concatenate([0.5 * (u + u_old), vort, acc, work.phi[None]]).reshape(
        coupling.NODE_FIELDS, -1).T.copy()
    coupling.interpolate_coupling_fields(record, work.nodes, work.weights, volume, exclude_self,
                                         *outs)
    expected = []
    for field in (0.5 * (u + u_old), vort, acc):
        e = np.empty((n, 3))
        coupling.interpolate_vector(field, work.nodes, work.weights, e)
        expected.append(e)
    phi_p = np.empty(n)
    coupling.interpolate_scalar(work.phi, work.nodes, work.weights, phi_p)
    own = np.empty(n)
    coupling.self_volume_fraction(work.weights, volume, own)
    expected += [np.maximum(phi_p - own, 0.0) if exclude_self else phi_p, own, phi_p]
    for got, want in zip(outs, expected):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)
    assert (outs[3] < phi_p).all() == exclude_self


def smoothed_momentum_reference(g, fluid, share):
    """The stencil written out with NumPy: G' = G + s sum_faces (G_nb - G) over fluid
    neighbours inside the box (closed, no wrap)."""
    new = g.copy()
    for axis in range(3):
        for step in (-1, 1):
            nb_g = np.roll(g, -step, axis=axis + 1)
            nb_fluid = np.roll(fluid, -step, axis=axis)
            edge = [slice(None)] * 3
            edge[axis] = -1 if step == 1 else 0
            nb_fluid[tuple(edge)] = False  # closed box: no wrap
            open_face = fluid & nb_fluid
            new += share * np.where(open_face, nb_g - g, 0.0)
    return new


def test_smoothing_is_one_explicit_diffusion_step_of_the_fluid_momentum(pipe_case):
    # G = (1 - phi) F, smoothed by the NumPy stencil; F' = G' / (1 - phi), zero on solid nodes
    rng, solid, _, work, volume = pipe_case
    work.deposit(volume * 30)
    force = rng.normal(size=(3,) + solid.shape)
    force[:, solid] = 0.0
    share = 0.1
    fraction = 1.0 - np.minimum(work.phi, forces.SOLIDS_FRACTION_CLIP)
    g = force * fraction
    fluid = ~solid
    expected = np.where(fluid, smoothed_momentum_reference(g, fluid, share) / fraction, force)
    out = np.full_like(force, np.nan)
    coupling.momentum_to_force(g, work.phi, work.solid, work.periodic, share, out)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-13)


@pytest.mark.parametrize("share", [0.0, 0.1])
def test_spreading_momentum_and_dividing_once_equals_smoothing_the_force(pipe_case, share):
    # the step's path (G = -sum W F_h, smoothed, / (1 - phi) once) against the force spread
    # with NumPy, converted to G = (1 - phi) F, smoothed by the NumPy stencil and divided back
    rng, solid, _, work, volume = pipe_case
    work.deposit(volume * 30)
    fluid_on_particle = rng.normal(size=(len(volume), 3))
    fraction = 1.0 - np.minimum(work.phi, forces.SOLIDS_FRACTION_CLIP)
    g = reaction_force_reference(work, fluid_on_particle) * fraction
    reference = np.where(~solid, smoothed_momentum_reference(g, ~solid, share) / fraction, 0.0)
    force = reaction_force(work, fluid_on_particle, share)
    np.testing.assert_allclose(force, reference, rtol=0, atol=1e-14 * np.abs(reference).max())
    assert np.all(force[:, solid] == 0.0)


def test_the_coupling_sees_the_velocity_of_the_step_before():
    # Du/Dt and the beads' two-step mean need u^(n-1): the coupling reads it from the fluid's
    # second velocity buffer instead of a copy, which must hold exactly the velocity before
    # (and, in a checkpoint, is restored with that buffer)
    from conftest import tiny_bed_config

    from solver.config import load_config
    from solver.simulation import FluidizedBed

    bed = FluidizedBed(load_config(tiny_bed_config()).lattice())
    assert np.array_equal(bed.fluid.previous_velocity, bed.fluid.velocity)
    for _ in range(5):
        before = bed.fluid.velocity.copy()
        bed.step()
        assert np.array_equal(bed.fluid.previous_velocity, before)
        assert not np.shares_memory(bed.fluid.previous_velocity, bed.fluid.velocity)
