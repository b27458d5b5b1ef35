"""The reproduction of Hu, Palazzolo & Karkoub (2016): its runs (`runs`), the numbers and trends
it states with how each is measured (`claims`), and `drilljax reproduce` (`reproduce`), which runs
them and writes the figures and the comparison table. Uses the public API only."""
