// Peer benchmark scene "chrome spheres" for POV-Ray 3.7 (see README.md).
// Z is up, as in chrome.ray; POV-Ray is left-handed, so y is mirrored
// (the camera's `right` vector is negated) to keep the same picture.
#version 3.7;
global_settings { assumed_gamma 1.0 max_trace_level 5 }

camera {
  perspective
  location <0, -10, 3>
  sky <0, 0, 1>
  up <0, 0, 1>
  right <-1, 0, 0>
  angle 40
  look_at <0, 0, 1>
}

background { rgb 0 }

// The sphere light: an 8x8 jittered array of point lights spread over the
// light's disc (POV-Ray has no spherical light), total brightness as chrome.ray.
light_source {
  <5, -5, 10>
  color rgb 1.07
  area_light <4, 0, 0>, <0, 4, 0>, 8, 8
  jitter
  circular
  orient
}

#declare Chrome = finish { ambient 0 diffuse 0 specular 1 roughness 1/200 reflection 0.8 }

plane { z, 0 pigment { rgb 0.6 } finish { ambient 0 diffuse 1 } }
// Glossy chrome: POV-Ray blurs reflections only through a fine bump pattern.
sphere { <-2.2, 0, 1>, 1 pigment { rgb 1 } finish { Chrome } normal { bumps 0.05 scale 0.01 } }
sphere { <0, 0, 1>, 1 pigment { rgb <0.7, 0.1, 0.1> } finish { ambient 0 diffuse 1 specular 0.5 roughness 1/40 } }
sphere { <2.2, 0, 1>, 1 pigment { rgb 1 } finish { Chrome } normal { bumps 0.05 scale 0.01 } }
