"""Index layout of the state vector, the packed parameter vector and the auxiliary outputs.

The numba kernel and the NumPy reference share these indices (module-level ints are
compile-time constants in numba).

State (S_*): stator modal coordinates and rates, rotor centre-of-mass position and velocity
in the stator frame, the angles (a, b, c) of R = Rx(a)·Ry(b)·Rz(c), the body-frame angular
velocity, the drive phase ψ (v_A = V_A cos ψ), and energy accumulators that integrate
power terms alongside the motion (for the energy balance).
"""

# --- state -----------------------------------------------------------------------------
S_XI = 0          # xi_A, xi_B
S_XID = 2         # dxi_A, dxi_B
S_POS = 4         # x, y, z of the centre of mass
S_VEL = 7         # vx, vy, vz
S_ANG = 10        # a, b, c
S_OMB = 13        # body-frame angular velocity
S_PHASE = 16      # drive phase psi
S_E_DRIVE = 17    # ∫ (Y v)·dxi dt: work of the piezo on the modes
S_D_MODAL = 18    # ∫ dxi·C·dxi dt
S_D_FRICTION = 19  # ∫ friction dissipation
S_D_CONTACT = 20  # ∫ contact-layer viscous dissipation
S_D_SPRING = 21   # ∫ dissipation of the support: spring, bearing and crash-stop damping
S_W_LOAD = 22     # ∫ power of the external (and holding) wrench on the rotor
N_STATE = 23

# --- packed parameters -----------------------------------------------------------------
P_N = 0            # nodal diameters
P_MODAL_M = 1
P_MODAL_K = 2
P_MODAL_C = 3
P_COUPLING = 4     # Y, N/V
P_CAP = 5          # C_p, F
P_VA = 6
P_VB = 7
P_PHI = 8          # phase of B relative to A
P_OMEGA = 9        # drive angular frequency rad/s
P_MASS = 10
P_I_TILT = 11
P_I_AXIAL = 12
P_H_COM = 13       # centre of mass above the contact face
P_CONE = 14        # tan of the face cone angle
P_RHO_REF = 15
P_CURV = 16
P_KZ = 17
P_KR = 18
P_KA = 19
P_CZ = 20
P_CR = 21
P_CA = 22
P_PRELOAD = 23
P_MISALIGN = 24
P_CLEARANCE = 25
P_K_CONTACT = 26
P_C_CONTACT = 27
P_MU = 28
P_SLIP_REG = 29
P_LOAD_TZ = 30
P_BIAS_X = 31
P_BIAS_Y = 32
P_FORCE_X = 33
P_FORCE_Y = 34
P_HOLD_SPIN = 35   # 1.0: body spin rate held constant (speed–torque points)
P_FACE_FLOOR = 36  # lowest point of the face profile over the radii nodes can reach
P_NODE_BLOCK = 37  # nodes per block of equal radius, rise and levers, angle increasing (0: none); teeth.node_block_length
P_STOP_HALF = 38   # half the arm's stroke between its crash stops (0: free rotation)
P_STOP_K = 39      # crash-stop stiffness, N·m/rad
P_STOP_C = 40      # crash-stop damping, N·m·s/rad
P_SYMMETRY = 41    # m of the contact's m-fold rotational symmetry (1: none); teeth.rotational_symmetry
N_PARAMS = 42

# --- auxiliary outputs of one right-hand-side evaluation --------------------------------
A_FORCE = 0        # contact force on the rotor, stator frame (3)
A_MOMENT = 3       # contact moment on the rotor about its centre of mass (3)
A_QMODAL = 6       # modal contact forces (2)
A_CONTACTS = 8     # number of nodes in contact
A_ELASTIC = 9      # elastic energy stored in the contact layer
A_HOLD_TORQUE = 10  # body-z torque that holds a prescribed spin
N_AUX = 11

# --- auxiliary outputs of the averaged model (period means and first harmonics) --------
# The state layout is shared, with S_XI holding Re(X_A), Re(X_B) and S_XID Im(X_A), Im(X_B)
# of the complex envelopes: ξ = Re(X·e^{iψ}).
AA_FORCE = 0        # period-mean contact force on the rotor (3)
AA_MOMENT = 3       # period-mean contact moment about the centre of mass (3)
AA_QMODAL = 6       # first harmonic of the modal contact forces: Re A, Re B, Im A, Im B
AA_CONTACTS = 10    # time-mean share of nodes in contact (count)
AA_ELASTIC = 11     # period-mean elastic energy of the contact layer
AA_HOLD_TORQUE = 12
AA_FORCE_H1 = 13    # first harmonic of the contact force on the rotor: Re (3), Im (3)
AA_MOMENT_H1 = 19   # first harmonic of the contact moment: Re (3), Im (3)
N_AUX_AVERAGED = 25
