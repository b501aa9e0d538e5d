//! UR3/UR3e kinematics and the robot stage of PanelShield (in progress: issue 6).
#![deny(missing_docs)]
