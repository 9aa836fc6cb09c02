MODULE GranularEgm
  !
  ! granular: the IRB120 controller's side of EGM (Externally Guided Motion), joint mode.
  !
  ! Load this module into the robot's motion task (T_ROB1) and start it from main. It sets up
  ! EGM once and then lets the host (the cell PC's `granular`) guide the six joints, session
  ! after session, for as long as the program runs. When the host stops answering for
  ! comm_timeout seconds (it was closed, restarted or paused), RAPID raises ERR_UDPUC_COMM;
  ! the ERROR handler below sets EGM up again and waits for the host, holding the arm still.
  !
  ! The values below must agree with the host's cell file and with the controller's
  ! configuration (host/hardware/controller/README.md); tests/hardware checks that they do:
  !   egm_device       the UDPUC transmission protocol's name (SIO.cfg) and the cell file's
  !                    robot.egm_device
  !   egm_config       the External Motion Interface Data set's name (MOC.cfg)
  !   comm_timeout     the cell file's robot.comm_timeout_s (s)
  !   sample_rate      the host's 4 ms EGM period (ms)
  !   band_j1..band_j6 the cell file's robot.convergence_band_deg, joint by joint (deg)
  ! The host's UDP port is not named here: it is the RemotePortNumber of the UDPUC device.
  !
  LOCAL CONST string egm_device:="EGM_CELL";
  LOCAL CONST string egm_config:="granular_joint";
  ! Seconds without a packet from the host before ERR_UDPUC_COMM. The host answers every
  ! packet, between motions too (its keepalive), so 1 s only passes when it really stopped.
  LOCAL CONST num comm_timeout:=1;
  ! The EGM cycle, ms (a multiple of 4). The host streams one reference every 4 ms.
  LOCAL CONST num sample_rate:=4;
  ! Low-pass filter of the references, Hz (the same as the set's filter bandwidth, MOC.cfg).
  LOCAL CONST num lp_filter:=20;
  ! The controller's bound on the speed deviation, deg/s: above every joint speed the host's
  ! planner lets through (its robot limits: at most 420 deg/s, on axis 6), so it never cuts
  ! a planned motion short. The host itself refuses a reference 10 deg from the feedback.
  LOCAL CONST num max_speed_deviation:=500;
  ! A session ends when every joint has stayed inside its band for cond_time seconds. The
  ! host holds the arm still while it waits on the scale or the camera; a long cond_time
  ! keeps that from ending sessions (the host rides through a restart between motions).
  LOCAL CONST num cond_time:=600;
  ! Ramps in and out of a session, s. Short: a session may start just before a motion.
  LOCAL CONST num ramp_in_time:=0.1;
  LOCAL CONST num ramp_out_time:=0.1;
  ! Convergence bands, deg, one per joint: [min, max] deviation from the host's reference.
  LOCAL CONST egm_minmax band_j1:=[-0.1,0.1];
  LOCAL CONST egm_minmax band_j2:=[-0.1,0.1];
  LOCAL CONST egm_minmax band_j3:=[-0.1,0.1];
  LOCAL CONST egm_minmax band_j4:=[-0.1,0.1];
  LOCAL CONST egm_minmax band_j5:=[-0.1,0.1];
  LOCAL CONST egm_minmax band_j6:=[-0.1,0.1];

  LOCAL VAR egmident egm_id;
  ! Comm timeouts since the program started (shown on the FlexPendant now and then; it
  ! starts again at 1 after a million, to stay an exact integer).
  LOCAL VAR num comm_timeouts:=0;

  PROC main()
    egm_setup;
    WHILE TRUE DO
      ! One EGM session: the host guides the joints until the session ends.
      EGMActJoint egm_id\Tool:=tool0\WObj:=wobj0\J1:=band_j1\J2:=band_j2\J3:=band_j3
        \J4:=band_j4\J5:=band_j5\J6:=band_j6\LpFilter:=lp_filter\SampleRate:=sample_rate
        \MaxSpeedDeviation:=max_speed_deviation;
      EGMRunJoint egm_id,EGM_STOP_HOLD\J1\J2\J3\J4\J5\J6\CondTime:=cond_time
        \RampInTime:=ramp_in_time\RampOutTime:=ramp_out_time\PosCorrGain:=1;
    ENDWHILE
  ERROR
    IF ERRNO=ERR_UDPUC_COMM THEN
      ! No packet from the host for comm_timeout: the session is over. Set EGM up afresh
      ! and go on after the failed EGMRunJoint, which is the top of the loop: a new
      ! EGMActJoint and EGMRunJoint, which waits for the host again. (RETRY would run
      ! EGMRunJoint again on an identity that was reset and is no longer activated.)
      comm_timeouts:=comm_timeouts+1;
      IF comm_timeouts>=1000000 comm_timeouts:=1;
      IF comm_timeouts=1 OR comm_timeouts MOD 60=0 THEN
        TPWrite "GranularEgm: no EGM data from the host; waiting. Timeouts:"\Num:=comm_timeouts;
      ENDIF
      egm_setup;
      TRYNEXT;
    ENDIF
    ! Any other error (a wrong device or set name, a reference outside the joint limits, a
    ! supervision stop) stops the program with its message in the event log.
    RAISE;
  ENDPROC

  ! Gets a fresh EGM identity and binds it to the UDPUC device, in joint mode.
  LOCAL PROC egm_setup()
    EGMReset egm_id;
    EGMGetId egm_id;
    EGMSetupUC ROB_1,egm_id,egm_config,egm_device\Joint\CommTimeout:=comm_timeout;
  ENDPROC
ENDMODULE
