"""A line-by-line transcription of iKin's ``CartesianHelper::computeFixationPointData`` (the oracle).

icub-main ``src/libraries/iKin/src/iKinHlp.cpp`` (BSD-3-Clause, IIT), both overloads: the fixation
point, and its 3 x 3 Jacobian over (tilt, version, vergence). iKin's matrices are 4 x 4 poses with
``H(3,3)`` zeroed, so every ``dot(A, i, B, j)`` runs over four rows whose fourth term vanishes;
here the columns are 4-vectors the same way. ``fixed=True`` corrects the two places in the left
part where iKin uses the tilt's ``dqty1`` instead of the pan's ``dqty1L`` / ``dqty1R`` (see
tests/test_gaze_fixation.py, which measures the difference).

Inputs, per eye: ``H`` (4, 4) the eye pose; ``geo`` (6, 2) iKin's GeoJacobian columns over (tilt,
pan of that eye); ``anaz`` (3, 2) iKin's AnaJacobian(2) rows 0..2 (d z-axis / d (tilt, pan)).
"""

import numpy as np

IKIN_ALMOST_ZERO = 1e-6


def _col4(M, j):
    v = np.zeros(4)
    v[: min(4, M.shape[0])] = M[: min(4, M.shape[0]), j]
    return v


def fixation_point(HL, HR):
    HL, HR = HL.copy(), HR.copy()
    HL[3, 3] = HR[3, 3] = 0.0
    qty1 = HR[:, 2] @ HL[:, 2]
    H1 = HL - HR
    H2L = HL - qty1 * HR
    H2R = qty1 * HL - HR
    qty2L = H2L[:, 2] @ H1[:, 3]
    qty2R = H2R[:, 2] @ H1[:, 3]
    qty3 = qty1 * qty1 - 1.0
    if abs(qty3) < IKIN_ALMOST_ZERO:
        return None
    tL, tR = qty2L / qty3, qty2R / qty3
    return 0.5 * (HL[:3, 3] + tL * HL[:3, 2] + HR[:3, 3] + tR * HR[:3, 2])


def fixation_data(HL, HR, geoL, geoR, anazL, anazR, fixed=False):
    HL, HR = HL.copy(), HR.copy()
    HL[3, 3] = HR[3, 3] = 0.0
    GL, GR = np.zeros((6, 2)), np.zeros((6, 2))
    GL[:], GR[:] = geoL, geoR
    AL, AR = np.zeros((6, 2)), np.zeros((6, 2))
    AL[:3], AR[:3] = anazL, anazR  # rows 3..5 only ever meet H(3, 2) = 0

    def dot(A, i, B, j):
        n = min(A.shape[0], B.shape[0])
        return float(A[:n, i] @ B[:n, j])

    qty1 = dot(HR, 2, HL, 2)
    H1 = HL - HR
    H2L = HL - qty1 * HR
    H2R = qty1 * HL - HR
    H3 = np.zeros((4, 4))
    qty2L = dot(H2L, 2, H1, 3)
    qty2R = dot(H2R, 2, H1, 3)
    qty3 = qty1 * qty1 - 1.0
    if abs(qty3) < IKIN_ALMOST_ZERO:
        return None
    tL, tR = qty2L / qty3, qty2R / qty3

    # left part
    Hz = HL[:, 2]
    M = GL[0:4, 0:2] + tL * AL[0:4, 0:2]
    j = 0
    dqty1 = dot(AR, j, HL, 2) + dot(HR, 2, AL, j)
    H3[:3, 2] = AL[:3, j] - dqty1 * HR[:3, 2] - qty1 * AR[:3, j]
    dqty2 = dot(H3, 2, H1, 3) + dot(H2L, 2, GL - GR, j)
    dfp1 = M[:, j] + Hz * ((dqty2 - 2.0 * qty1 * qty2L * dqty1 / qty3) / qty3)
    j = 1
    dqty1L = dot(HR, 2, AL, j)
    H3[:3, 2] = AL[:3, j] - (dqty1L if fixed else dqty1) * HR[:3, 2]
    dqty2L = dot(H3, 2, H1, 3) + dot(H2L, 2, GL, j)
    dfpL1 = M[:, j] + Hz * ((dqty2L - 2.0 * qty1 * qty2L * dqty1L / qty3) / qty3)
    dqty1R = dot(AR, j, HL, 2)
    H3[:3, 2] = -(dqty1R if fixed else dqty1) * HR[:3, 2] - qty1 * AR[:3, j]
    dqty2R = dot(H3, 2, H1, 3) + dot(H2L, 2, -1.0 * GR, j)
    dfpR1 = Hz * ((dqty2R - 2.0 * qty1 * qty2L * dqty1R / qty3) / qty3)

    # right part
    Hz = HR[:, 2]
    M = GR[0:4, 0:2] + tR * AR[0:4, 0:2]
    j = 0
    dqty1 = dot(AR, j, HL, 2) + dot(HR, 2, AL, j)
    H3[:3, 2] = qty1 * AL[:3, j] + dqty1 * HL[:3, 2] - AR[:3, j]
    dqty2 = dot(H3, 2, H1, 3) + dot(H2R, 2, GL - GR, j)
    dfp2 = M[:, j] + Hz * ((dqty2 - 2.0 * qty1 * qty2R * dqty1 / qty3) / qty3)
    j = 1
    dqty1L = dot(HR, 2, AL, j)
    H3[:3, 2] = qty1 * AL[:3, j] + dqty1L * HL[:3, 2]
    dqty2L = dot(H3, 2, H1, 3) + dot(H2R, 2, GL, j)
    dfpL2 = Hz * ((dqty2L - 2.0 * qty1 * qty2R * dqty1L / qty3) / qty3)
    dqty1R = dot(AR, j, HL, 2)
    H3[:3, 2] = dqty1R * HL[:3, 2] - AR[:3, j]
    dqty2R = dot(H3, 2, H1, 3) + dot(H2R, 2, -1.0 * GR, j)
    dfpR2 = M[:, j] + Hz * ((dqty2R - 2.0 * qty1 * qty2R * dqty1R / qty3) / qty3)

    fp = 0.5 * (HL[:3, 3] + tL * HL[:3, 2] + HR[:3, 3] + tR * HR[:3, 2])
    J = np.zeros((3, 3))
    J[:, 0] = 0.50 * (dfp1[:3] + dfp2[:3])
    J[:, 1] = 0.50 * (dfpL1[:3] + dfpR1[:3] + dfpL2[:3] + dfpR2[:3])
    J[:, 2] = 0.25 * (dfpL1[:3] - dfpR1[:3] + dfpL2[:3] - dfpR2[:3])
    return fp, J
