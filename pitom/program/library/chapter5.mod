%%%
  VERSION:1
  LANGUAGE:ENGLISH
%%%
! The thesis' Chapter 5 experiment (Section 5.5, Figure 5.15, Table 5.3) on puma560:
! J-L-L from the home position (TCP at [596.3, -150.05, 657.48] mm, tool z along base +x),
! 100 mm between waypoints, 20 mm zones (a Bezier corner for J-L, an arc for L-L), a stop at p3.
! The speed is the experiment's variable: pitom run --speeds 100,500,1000 replaces v1000.
! Targets are in mm in the base frame (wobj0); confdata [cf1, cf4, cf6, cfx] as a controller
! would record them (axis quadrants, cfx bit 0 = sign of axis 5).
MODULE Chapter5
  CONST robtarget p1 := [[696.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0], [0, 0, 0, 0], [9E+09, 9E+09, 9E+09, 9E+09, 9E+09, 9E+09]];
  CONST robtarget p2 := [[696.3, -50.05, 657.48], [0.707107, 0, 0.707107, 0], [0, 0, -1, 0], [9E+09, 9E+09, 9E+09, 9E+09, 9E+09, 9E+09]];
  CONST robtarget p3 := [[696.3, -50.05, 557.48], [0.707107, 0, 0.707107, 0], [0, 0, -1, 0], [9E+09, 9E+09, 9E+09, 9E+09, 9E+09, 9E+09]];

  PROC main()
    ! from home (the run starts there)
    MoveJ p1, v1000, z20, tool0;
    MoveL p2, v1000, z20, tool0;
    MoveL p3, v1000, fine, tool0;
  ENDPROC
ENDMODULE
