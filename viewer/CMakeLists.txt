# hexconform_viewer: the GLFW/OpenGL viewer (issue: viewer). Empty until it lands.
