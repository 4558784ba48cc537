"""The model: names, anthropometry, URDF writer and loader, kinematics, postures."""
