<Lab Name="ciberrato open field" Width="28" Height="14">
    <Beacon X="22" Y="7" Height="2"/>
    <Target X="22" Y="7" Radius="2"/>
</Lab>
