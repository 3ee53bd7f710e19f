<!-- Peer benchmark scene "chrome spheres" for Mitsuba 3 (see README.md):
     a path tracer (light and BSDF samples combined by multiple importance
     sampling) cut at 7 segments: an eye ray, up to 5 reflections as
     chrome.ray's maxdepth 5, and the shadow ray. (Mitsuba's "direct"
     integrator, used before, does not trace reflections: its chrome spheres
     showed only the light, never the floor or each other.) Diffuse surfaces
     also take light bounced off other surfaces here, which chrome.ray's
     Rayshade model does not. Override with -Dspp=N. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path">
        <integer name="max_depth" value="7"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, -10, 3" target="0, 0, 1" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="512"/>
            <integer name="height" value="512"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- The floor: a 100 x 100 square at z = 0 (Mitsuba has no infinite plane). -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="50"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6"/>
        </bsdf>
    </shape>

    <!-- Chrome: rough conductor, GGX alpha 0.1 (about Phong exponent 200). -->
    <bsdf type="roughconductor" id="chrome">
        <string name="material" value="Cr"/>
        <string name="distribution" value="ggx"/>
        <float name="alpha" value="0.1"/>
    </bsdf>
    <shape type="sphere">
        <point name="center" x="-2.2" y="0" z="1"/>
        <float name="radius" value="1"/>
        <ref id="chrome"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="1"/>
        <float name="radius" value="1"/>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.7, 0.1, 0.1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="2.2" y="0" z="1"/>
        <float name="radius" value="1"/>
        <ref id="chrome"/>
    </shape>

    <!-- The light: a sphere of radius 2 and radiance 40. -->
    <shape type="sphere">
        <point name="center" x="5" y="-5" z="10"/>
        <float name="radius" value="2"/>
        <emitter type="area">
            <rgb name="radiance" value="40"/>
        </emitter>
    </shape>
</scene>
