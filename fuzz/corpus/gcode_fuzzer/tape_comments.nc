%
O1000 (program name)
N5 G90 G21 ; semicolon comment G41
N10 G0 X1 (mid) Y2 Z3 (end)
/N15 G1 X4 F300
%
after the tape end
