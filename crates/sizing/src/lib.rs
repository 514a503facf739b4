//! Sizing fields H(p): constant, analytic (RON), control-space interpolation of surface sizes (Du–Wang 2003 §2.1), and the Lloyd density rho = H^-5 (§4.1).
