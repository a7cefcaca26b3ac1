"""What a rider sees: kinematics of the bodies for drawing, meshes built
from the bicycle's parameters, the moderngl scene, cameras, HUD, the
interactive app and offscreen frames. The physics knows nothing of this;
the renderer only reads states."""
