//! Navigation: EKF dead reckoning from IMU, compass, DVL, depth and surface GPS.
