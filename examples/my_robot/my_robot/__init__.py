"""my_robot: an example project that builds its tasks on frida_bt's packaged trees."""
