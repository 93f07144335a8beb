"""What the arm is asked to do and how: references, controllers, and the error dynamics they design.

``references`` (``reference(t) -> (p_ref, pd_ref, pdd_ref)``), ``controllers``
(``controller(t, q, qd) -> tau``), ``error_dynamics`` (the closed-form
solution of e'' + K_D e' + K_P e = 0). Imports only :mod:`rrarm.model`.
"""

__all__: list[str] = []
