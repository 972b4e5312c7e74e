"""The compiled observation, reward and episode end of the environments, in one pass.

Kept apart from :mod:`seapilot.envs.task` so that the compiled-kernel cache, keyed on
the source of every kernel module (:mod:`seapilot.jitcache`), is not invalidated by edits
to the task's documentation.  The numpy forms are
:meth:`~seapilot.envs.task.HeadingTask.observe` and
:meth:`~seapilot.envs.task.HeadingTask.reward`; the kernel is tested against them.
"""

from __future__ import annotations

from .. import angles as an
from ..jitcache import inline_jit, kernel_jit

__all__ = ["outcome_kernel"]

_jit = kernel_jit(nogil=True, error_model="numpy")
_heading_error = inline_jit(error_model="numpy")(an.heading_error)


@_jit
def outcome_kernel(r, psi, delta, before, k, ref_h, ref_r, ref_a, sens_h, sens_r, q, obs,
                   reward, terminated, truncated):
    """Observations, and (if ``q[12] > 0``) rewards and episode ends, of ``n`` ships.

    The compiled form of the numpy :meth:`~seapilot.envs.task.HeadingTask.observe` and
    :meth:`~seapilot.envs.task.HeadingTask.reward`, in one pass for all ships.  ``q`` is
    :meth:`~seapilot.envs.task.HeadingTask.outcome_parameters`; ``sens_h`` and
    ``sens_r`` have zero rows for perfect sensors.  Writes ``obs`` (n, 5), ``reward``,
    ``terminated`` and ``truncated``.
    """
    limit, r_scale, max_rudder, a_scale = q[0], q[1], q[2], q[3]
    h_hi, r_hi, a_hi = q[4], q[5], q[6]
    sensing = sens_h.shape[0] > 0
    for j in range(r.shape[0]):
        kj = k[j]
        psi_j = psi[j]
        r_j = r[j]
        if sensing:
            psi_j = psi_j + sens_h[j, kj]
            r_j = r_j + sens_r[j, kj]
        # The true heading error; with perfect sensors it is also the one observed.
        e = _heading_error(psi[j], ref_h[kj])
        v0 = (_heading_error(psi_j, ref_h[kj]) if sensing else e) / limit
        v1 = r_j / r_scale
        v2 = delta[j] / max_rudder
        v3 = ref_r[kj] / r_scale
        v4 = ref_a[kj] / a_scale
        obs[j, 0] = min(max(v0, -h_hi), h_hi)
        obs[j, 1] = min(max(v1, -r_hi), r_hi)
        obs[j, 2] = min(max(v2, -1.0), 1.0)
        obs[j, 3] = min(max(v3, -r_hi), r_hi)
        obs[j, 4] = min(max(v4, -a_hi), a_hi)
        if q[12] > 0.0:
            x = e / q[7]
            y = (delta[j] - before[j]) / q[10] / q[9]
            rw = -(x * x + q[8] * (y * y))
            ended = abs(e) > limit
            if ended:
                rw = rw - q[13] * (q[11] - kj)
            reward[j] = rw
            terminated[j] = ended
            truncated[j] = (kj == q[11]) and not ended
