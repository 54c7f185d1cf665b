"""Multibody side: Pinocchio gimbal kinematics and the Exudyn flexible-multibody model."""
